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
//     "shading": {"ambient": 0.3, "diffuse": 0.7, "specular": 0.2, "shininess": 24}
//                                 // optional: headlight shading from gradients; false for none
//   }
// Control points must have increasing values; the function is constant beyond the end points.
#pragma once

#include <array>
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

  // Colour and opacity at `value` for a volume of range [vmin, vmax] (used for "normalized").
  std::array<double, 4> evaluate(double value, double vmin, double vmax) const;
};

// Parses the JSON above; throws std::runtime_error "<what>: <problem>" on bad JSON, missing or
// malformed fields, values out of range or not increasing.
TransferFunction parse_transfer_function(std::string_view json_text, const std::string& what);

// The names of the presets: ct-skin, ct-bone, mri, cube.
std::vector<std::string> transfer_presets();

// The JSON text of --transfer `spec`: a preset name, else the contents of the file at that
// path. Throws std::runtime_error for an unknown preset that is not a readable file.
std::string transfer_function_text(const std::string& spec);

}  // namespace sortlast
