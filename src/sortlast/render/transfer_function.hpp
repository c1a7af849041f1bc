// Piecewise-linear transfer functions: scalar value -> colour and opacity, read from JSON.
//
//   {
//     "domain": "value",          // control points in the volume's units, or "normalized":
//                                 //   0..1 over the volume's [min, max]
//     "opacity": [[v, a], ...],   // opacity per `opacity_unit` of ray length, a in [0, 1]
//     "color": [[v, r, g, b], ...]    // optional, channels in [0, 1]; or
//     "intensity": [[v, i], ...],     //   a grey ramp; white when neither is given
//     "opacity_unit": 1.0,        // optional: world length the opacities are for
//                                 //   (default: the smallest voxel spacing)
//     "shading": {"ambient": 0.3, "diffuse": 0.7, "specular": 0.2, "shininess": 24},
//                                 // optional: headlight shading from gradients; false for none
//     "name": "...",              // optional, for the legend and exports
//     "nan_color": [r, g, b]      // optional, for the legend and exports (NaN voxels stay
//                                 //   transparent in the volume)
//   }
// A ParaView colour-map preset is read too (render/paraview_preset.hpp): JSON that is an array,
// or an object holding "RGBPoints".
// Control points must have increasing values; the function is constant beyond the end points.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace sortlast {

struct Shading {
  bool enabled = false;
  double ambient = 0.3, diffuse = 0.7, specular = 0.2, shininess = 24;
};

struct TransferFunction {
  bool normalized = false;
  double opacity_unit = 0;  // 0: the smallest voxel spacing
  std::vector<std::array<double, 2>> opacity;  // (value, opacity)
  std::vector<std::array<double, 4>> color;    // (value, r, g, b)
  Shading shading;
  std::string name;                                 // empty when the JSON gave none
  std::optional<std::array<double, 3>> nan_color;   // not used by the ray caster

  // Colour and opacity at `value` for a volume of range [vmin, vmax] (used for "normalized").
  std::array<double, 4> evaluate(double value, double vmin, double vmax) const;
};

// Parses the JSON above, or a ParaView preset (the first, for an array of them); throws std::runtime_error "<what>: <problem>" on bad JSON, missing or
// malformed fields, values out of range or not increasing.
TransferFunction parse_transfer_function(std::string_view json_text, const std::string& what);

// The names of the presets: ct-skin, ct-bone, mri, cube.
std::vector<std::string> transfer_presets();

// The JSON text of --transfer `spec`: a preset name, else the contents of the file at that
// path, else for `file:NAME` the ParaView preset NAME of that file. A file of ParaView presets
// gives the text of one preset, its first when no NAME is given. Throws std::runtime_error for
// an unknown preset that is not a readable file, or an unknown or malformed ParaView preset.
std::string transfer_function_text(const std::string& spec);

}  // namespace sortlast
