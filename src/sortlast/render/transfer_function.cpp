#include "sortlast/render/transfer_function.hpp"

#include "sortlast/render/paraview_preset.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

namespace sortlast {

namespace {

// Presets. CT values are Hounsfield units (air -1000, fat -100, soft tissue 40, bone 400+).
const std::map<std::string, std::string>& presets() {
  static const std::map<std::string, std::string> p = {
      // Low threshold: skin and everything inside it is visible, a dense image.
      {"ct-skin", R"({
        "domain": "value",
        "opacity": [[-1024, 0], [-500, 0], [-300, 0.15], [100, 0.25], [300, 0.5], [1500, 0.9]],
        "color": [[-500, 0.85, 0.55, 0.45], [0, 0.95, 0.75, 0.62], [300, 1.0, 0.95, 0.85],
                  [1500, 1.0, 1.0, 1.0]],
        "shading": {"ambient": 0.25, "diffuse": 0.75, "specular": 0.15, "shininess": 20}
      })"},
      // High threshold: bone only (above the head rest's plastic shell, ~350-550 HU), a sparse image.
      {"ct-bone", R"({
        "domain": "value",
        "opacity": [[-1024, 0], [600, 0], [800, 0.5], [1500, 0.95]],
        "color": [[600, 0.9, 0.8, 0.65], [1000, 1.0, 0.97, 0.9], [1500, 1.0, 1.0, 1.0]],
        "shading": {"ambient": 0.25, "diffuse": 0.75, "specular": 0.25, "shininess": 30}
      })"},
      // MRI (intensities normalised to the volume's range): brain tissue above the background.
      {"mri", R"({
        "domain": "normalized",
        "opacity": [[0, 0], [0.12, 0], [0.3, 0.05], [0.6, 0.2], [1, 0.5]],
        "color": [[0.12, 0.6, 0.45, 0.4], [0.4, 0.9, 0.75, 0.65], [1, 1, 1, 0.95]],
        "shading": {"ambient": 0.3, "diffuse": 0.7, "specular": 0.1, "shininess": 16}
      })"},
      // The synthetic volumes (values in [0, 1]): anything above half is solid.
      {"cube", R"({
        "domain": "normalized",
        "opacity": [[0, 0], [0.3, 0], [0.5, 0.6], [1, 0.9]],
        "color": [[0, 0.4, 0.7, 1.0], [1, 0.9, 0.95, 1.0]],
        "shading": {"ambient": 0.35, "diffuse": 0.65, "specular": 0.2, "shininess": 20}
      })"},
  };
  return p;
}

[[noreturn]] void fail(const std::string& what, const std::string& problem) {
  throw std::runtime_error(what + ": " + problem);
}

double number(const nlohmann::json& j, const std::string& what, const std::string& where) {
  if (!j.is_number()) fail(what, where + " must be a number");
  const double v = j.get<double>();
  if (!std::isfinite(v)) fail(what, where + " must be finite");
  return v;
}

template <std::size_t N>
std::vector<std::array<double, N>> points(const nlohmann::json& j, const std::string& what,
                                          const std::string& key, bool unit_channels) {
  if (!j.is_array() || j.empty()) fail(what, "\"" + key + "\" must be a non-empty array of points");
  std::vector<std::array<double, N>> out;
  for (std::size_t i = 0; i < j.size(); ++i) {
    const auto& p = j[i];
    const std::string where = "\"" + key + "\"[" + std::to_string(i) + "]";
    if (!p.is_array() || p.size() != N)
      fail(what, where + " must be an array of " + std::to_string(N) + " numbers");
    std::array<double, N> a{};
    for (std::size_t k = 0; k < N; ++k) a[k] = number(p[k], what, where);
    if (unit_channels)
      for (std::size_t k = 1; k < N; ++k)
        if (a[k] < 0 || a[k] > 1) fail(what, where + " has a channel outside [0, 1]");
    if (!out.empty() && a[0] <= out.back()[0])
      fail(what, "\"" + key + "\" values must increase (at index " + std::to_string(i) + ")");
    out.push_back(a);
  }
  return out;
}

// Linear interpolation in sorted control points, constant beyond the ends.
template <std::size_t N>
std::array<double, N> interpolate(const std::vector<std::array<double, N>>& pts, double v) {
  if (v <= pts.front()[0]) return pts.front();
  if (v >= pts.back()[0]) return pts.back();
  const auto it = std::upper_bound(pts.begin(), pts.end(), v,
                                   [](double x, const std::array<double, N>& p) { return x < p[0]; });
  const auto& b = *it;
  const auto& a = *(it - 1);
  const double f = (v - a[0]) / (b[0] - a[0]);
  std::array<double, N> out{};
  out[0] = v;
  for (std::size_t k = 1; k < N; ++k) out[k] = a[k] + f * (b[k] - a[k]);
  return out;
}

}  // namespace

std::array<double, 4> TransferFunction::evaluate(double value, double vmin, double vmax) const {
  double v = value;
  if (normalized) v = vmax > vmin ? (value - vmin) / (vmax - vmin) : 0.0;
  const double a = opacity.empty() ? 0.0 : interpolate(opacity, v)[1];
  std::array<double, 4> c{1, 1, 1, a};
  if (!color.empty()) {
    const auto rgb = interpolate(color, v);
    c = {rgb[1], rgb[2], rgb[3], a};
  }
  return c;
}

TransferFunction parse_transfer_function(std::string_view json_text, const std::string& what) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(json_text);
  } catch (const nlohmann::json::exception& e) {
    std::string msg = e.what();
    fail(what, "not valid JSON (" + msg.substr(0, 120) + ")");
  }
  if (j.is_array() || (j.is_object() && j.contains("RGBPoints")))
    return paraview_transfer_function(parse_paraview_preset(json_text, "", what));
  if (!j.is_object()) fail(what, "a transfer function must be a JSON object");
  static const char* known[] = {"domain", "opacity", "color", "intensity", "opacity_unit", "shading", "name",
                                "nan_color", "comment"};
  for (const auto& [key, value] : j.items()) {
    if (std::find(std::begin(known), std::end(known), key) == std::end(known))
      fail(what, "unknown key \"" + key + "\"");
  }
  TransferFunction tf;
  if (j.contains("domain")) {
    if (!j["domain"].is_string()) fail(what, "\"domain\" must be \"value\" or \"normalized\"");
    const auto d = j["domain"].get<std::string>();
    if (d == "normalized") tf.normalized = true;
    else if (d != "value") fail(what, "\"domain\" must be \"value\" or \"normalized\", not \"" + d + "\"");
  }
  if (!j.contains("opacity")) fail(what, "missing \"opacity\" points");
  tf.opacity = points<2>(j["opacity"], what, "opacity", true);
  if (j.contains("color") && j.contains("intensity")) fail(what, "give \"color\" or \"intensity\", not both");
  if (j.contains("color")) tf.color = points<4>(j["color"], what, "color", true);
  if (j.contains("intensity")) {
    for (const auto& p : points<2>(j["intensity"], what, "intensity", true))
      tf.color.push_back({p[0], p[1], p[1], p[1]});
  }
  if (j.contains("name")) {
    if (!j["name"].is_string()) fail(what, "\"name\" must be a string");
    tf.name = j["name"].get<std::string>();
  }
  if (j.contains("nan_color")) {
    const auto& n = j["nan_color"];
    if (!n.is_array() || n.size() != 3) fail(what, "\"nan_color\" must be [r, g, b]");
    std::array<double, 3> c{};
    for (std::size_t k = 0; k < 3; ++k) {
      c[k] = number(n[k], what, "\"nan_color\"[" + std::to_string(k) + "]");
      if (c[k] < 0 || c[k] > 1) fail(what, "\"nan_color\" has a channel outside [0, 1]");
    }
    tf.nan_color = c;
  }
  if (j.contains("opacity_unit")) {
    tf.opacity_unit = number(j["opacity_unit"], what, "\"opacity_unit\"");
    if (!(tf.opacity_unit > 0) || tf.opacity_unit > 1e9) fail(what, "\"opacity_unit\" must be positive");
  }
  if (j.contains("shading")) {
    const auto& s = j["shading"];
    if (s.is_boolean()) {
      tf.shading.enabled = s.get<bool>();
    } else if (s.is_object()) {
      tf.shading.enabled = true;
      for (const auto& [key, value] : s.items()) {
        double* field = key == "ambient" ? &tf.shading.ambient
                        : key == "diffuse" ? &tf.shading.diffuse
                        : key == "specular" ? &tf.shading.specular
                        : key == "shininess" ? &tf.shading.shininess : nullptr;
        if (!field) fail(what, "unknown shading key \"" + key + "\"");
        *field = number(value, what, "\"shading\"." + key);
        if (*field < 0 || *field > (key == "shininess" ? 1000.0 : 10.0))
          fail(what, "\"shading\"." + key + " is out of range");
      }
    } else {
      fail(what, "\"shading\" must be an object or a boolean");
    }
  }
  return tf;
}

std::vector<std::string> transfer_presets() {
  std::vector<std::string> names;
  for (const auto& [name, text] : presets()) names.push_back(name);
  return names;
}

namespace {

// The contents of the file at `path` (at most 16 MiB: a ParaView export of every preset is 0.2).
std::string file_text(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::file_size(path, ec) > (16u << 20))
    throw std::runtime_error(path + ": transfer function file larger than 16 MiB");
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  if (!in && !in.eof()) throw std::runtime_error(path + ": cannot read");
  return text.str();
}

}  // namespace

std::string transfer_function_text(const std::string& spec) {
  const auto it = presets().find(spec);
  if (it != presets().end()) return it->second;
  std::error_code ec;
  if (std::filesystem::is_regular_file(spec, ec)) {
    std::string text = file_text(spec);
    // A file of ParaView presets: its first, so the text every rank holds is one preset.
    if (is_paraview_preset_text(text)) return paraview_preset_text(text, "", spec);
    return text;
  }
  // file:NAME, split at the first ':' whose left part is a file.
  for (std::size_t colon = spec.find(':'); colon != std::string::npos; colon = spec.find(':', colon + 1)) {
    const std::string path = spec.substr(0, colon);
    if (!std::filesystem::is_regular_file(path, ec)) continue;
    const std::string name = spec.substr(colon + 1);
    if (name.empty()) throw std::runtime_error("--transfer " + spec + ": no preset name after ':'");
    return paraview_preset_text(file_text(path), name, path);
  }
  std::string names;
  for (const auto& n : transfer_presets()) names += (names.empty() ? "" : ", ") + n;
  throw std::runtime_error("--transfer " + spec + ": unknown preset and no such file (presets: " + names + ")");
}

}  // namespace sortlast
