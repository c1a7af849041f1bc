// ParaView colour-map presets, both ways: a preset (or a file of them, as ParaView's "Export
// presets" writes) read into a TransferFunction, and a TransferFunction written as a preset that
// ParaView's "Import presets" loads. docs/paraview-presets.md has the rules; in short:
//
//   [{"Name": "...", "ColorSpace": "RGB" | "HSV" | "Lab" | "Diverging" | "Step",
//     "RGBPoints": [x, r, g, b, ...],            // required, channels in [0, 1]
//     "Points": [x, opacity, midpoint, sharpness, ...],   // optional
//     "NanColor": [r, g, b], "HSVWrap": 0 | 1}]  // optional
//
// Colours are interpolated in ColorSpace as vtkColorTransferFunction does (ParaView's default
// HSVWrap 0; a missing ColorSpace is Diverging and an unknown one RGB, as ParaView applies them to
// a new colour map), opacity as vtkPiecewiseFunction does. Each curve is rescaled from its own
// first..last x to the data range, as ParaView's "apply preset" with rescaling does: the result is
// a TransferFunction in the normalized domain. Without "Points" the opacity is ParaView's default
// for a new opacity map, a ramp from 0 to 1 over the range.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "sortlast/render/transfer_function.hpp"

namespace sortlast {

enum class PresetColorSpace { rgb, hsv, lab, diverging, step };

// One preset as ParaView holds it, x in the preset's own units.
struct ParaViewPreset {
  std::string name;
  PresetColorSpace color_space = PresetColorSpace::diverging;
  bool hsv_wrap = false;
  std::vector<std::array<double, 4>> rgb_points;      // (x, r, g, b), x not decreasing
  std::vector<std::array<double, 4>> opacity_points;  // (x, opacity, midpoint, sharpness); may be empty
  std::optional<std::array<double, 3>> nan_color;

  // The colour at `x`, as vtkColorTransferFunction::GetColor gives it for these nodes (clamped
  // beyond the end nodes; a repeated x is a jump there).
  std::array<double, 3> color_at(double x) const;
  // The opacity at `x`, as vtkPiecewiseFunction::GetValue gives it for these nodes.
  double opacity_at(double x) const;
};

// True when `json_text` parses to a ParaView preset's shape: a JSON array, or an object holding
// "RGBPoints". False for anything else, including text that is not JSON.
bool is_paraview_preset_text(std::string_view json_text);

// The names of the presets in `json_text` (one preset object or an array of them), in order.
// Throws std::runtime_error "<what>: <problem>" when it is neither.
std::vector<std::string> paraview_preset_names(std::string_view json_text, const std::string& what);

// The preset called `name` in `json_text` (one preset object or an array of them); an empty
// name takes the first. Throws std::runtime_error "<what>: <problem>" for an unknown name (the
// message lists the names), a categorical (IndexedColors) or log-scaled preset, or a field that
// is missing, malformed or out of range.
ParaViewPreset parse_paraview_preset(std::string_view json_text, const std::string& name, const std::string& what);

// The JSON text of one preset object: the preset `name` of `json_text` (as parse_paraview_preset
// picks it), checked. For --transfer file.json:NAME, so the renderer's text is one preset.
std::string paraview_preset_text(std::string_view json_text, const std::string& name, const std::string& what);

// `preset` as a normalized-domain TransferFunction that matches ParaView's curves within 1/255
// everywhere: RGB colours and linear opacity (midpoint 0.5, sharpness 0) keep their points,
// anything else is sampled adaptively. NanColor and Name are kept; shading is off.
TransferFunction paraview_transfer_function(const ParaViewPreset& preset);

// `tf` as a ParaView preset file (an array of one preset called `name`, ColorSpace RGB, every
// midpoint 0.5 and sharpness 0) over the value range [lo, hi]: a normalized `tf` is scaled to it,
// and both curves are cut to it, so ParaView rescaling the preset to [lo, hi] gives `tf` back.
// Throws std::invalid_argument unless lo < hi, both finite.
std::string paraview_preset_json(const TransferFunction& tf, const std::string& name, double lo, double hi);

}  // namespace sortlast
