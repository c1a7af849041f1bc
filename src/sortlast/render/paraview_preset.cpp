#include "sortlast/render/paraview_preset.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <functional>
#include <numbers>
#include <sstream>
#include <stdexcept>

namespace sortlast {

namespace {

using Rgb = std::array<double, 3>;
using nlohmann::json;

[[noreturn]] void fail(const std::string& what, const std::string& problem) {
  throw std::runtime_error(what + ": " + problem);
}

// ---- colour spaces (the formulas of VTK's vtkMath, sRGB with the D65 white point) -----------

constexpr double kWhiteX = 0.9505, kWhiteY = 1.000, kWhiteZ = 1.089;

Rgb rgb_to_hsv(const Rgb& c) {
  const double cmax = std::max({c[0], c[1], c[2]}), cmin = std::min({c[0], c[1], c[2]});
  const double v = cmax, s = cmax > 0 ? (cmax - cmin) / cmax : 0.0;
  if (!(s > 0)) return {0.0, s, v};
  double h;
  if (c[0] == cmax) h = (c[1] - c[2]) / (cmax - cmin) / 6;
  else if (c[1] == cmax) h = 1.0 / 3 + (c[2] - c[0]) / (cmax - cmin) / 6;
  else h = 2.0 / 3 + (c[0] - c[1]) / (cmax - cmin) / 6;
  if (h < 0) h += 1;
  return {h, s, v};
}

Rgb hsv_to_rgb(const Rgb& hsv) {
  const double h = hsv[0], s = hsv[1], v = hsv[2];
  Rgb c;
  if (h > 1.0 / 6 && h <= 1.0 / 3) c = {(1.0 / 3 - h) * 6, 1, 0};
  else if (h > 1.0 / 3 && h <= 0.5) c = {0, 1, (h - 1.0 / 3) * 6};
  else if (h > 0.5 && h <= 2.0 / 3) c = {0, (2.0 / 3 - h) * 6, 1};
  else if (h > 2.0 / 3 && h <= 5.0 / 6) c = {(h - 2.0 / 3) * 6, 0, 1};
  else if (h > 5.0 / 6 && h <= 1.0) c = {1, 0, (1 - h) * 6};
  else c = {1, h * 6, 0};
  for (double& k : c) k = (s * k + (1 - s)) * v;
  return c;
}

double srgb_to_linear(double k) { return k > 0.04045 ? std::pow((k + 0.055) / 1.055, 2.4) : k / 12.92; }
double linear_to_srgb(double k) { return k > 0.0031308 ? 1.055 * std::pow(k, 1 / 2.4) - 0.055 : 12.92 * k; }
double lab_f(double t) { return t > 0.008856 ? std::cbrt(t) : 7.787 * t + 16.0 / 116; }
double lab_f_inverse(double t) { return t * t * t > 0.008856 ? t * t * t : (t - 16.0 / 116) / 7.787; }

Rgb rgb_to_lab(const Rgb& c) {
  const double r = srgb_to_linear(c[0]), g = srgb_to_linear(c[1]), b = srgb_to_linear(c[2]);
  const double x = r * 0.4124 + g * 0.3576 + b * 0.1805;
  const double y = r * 0.2126 + g * 0.7152 + b * 0.0722;
  const double z = r * 0.0193 + g * 0.1192 + b * 0.9505;
  const double fx = lab_f(x / kWhiteX), fy = lab_f(y / kWhiteY), fz = lab_f(z / kWhiteZ);
  return {116 * fy - 16, 500 * (fx - fy), 200 * (fy - fz)};
}

// Out-of-gamut results are scaled down to a largest channel of 1, then negatives cut to 0.
Rgb lab_to_rgb(const Rgb& lab) {
  const double fy = (lab[0] + 16) / 116, fx = lab[1] / 500 + fy, fz = fy - lab[2] / 200;
  const double x = kWhiteX * lab_f_inverse(fx), y = kWhiteY * lab_f_inverse(fy), z = kWhiteZ * lab_f_inverse(fz);
  Rgb c = {linear_to_srgb(x * 3.2406 + y * -1.5372 + z * -0.4986),
           linear_to_srgb(x * -0.9689 + y * 1.8758 + z * 0.0415),
           linear_to_srgb(x * 0.0557 + y * -0.2040 + z * 1.0570)};
  const double top = std::max({c[0], c[1], c[2]});
  if (top > 1)
    for (double& k : c) k /= top;
  for (double& k : c) k = std::max(k, 0.0);
  return c;
}

// Moreland's polar form of Lab: magnitude, saturation (angle from the L axis), hue.
Rgb lab_to_msh(const Rgb& lab) {
  const double m = std::sqrt(lab[0] * lab[0] + lab[1] * lab[1] + lab[2] * lab[2]);
  const double s = m > 0.001 ? std::acos(lab[0] / m) : 0.0;
  const double h = s > 0.001 ? std::atan2(lab[2], lab[1]) : 0.0;
  return {m, s, h};
}

Rgb msh_to_lab(const Rgb& msh) {
  return {msh[0] * std::cos(msh[1]), msh[0] * std::sin(msh[1]) * std::cos(msh[2]),
          msh[0] * std::sin(msh[1]) * std::sin(msh[2])};
}

// a1 - a2 brought into [-pi, pi].
double signed_angle_difference(double a1, double a2) {
  constexpr double pi = std::numbers::pi;
  double d = a1 - a2;
  if (d >= 0) {
    while (d >= 2 * pi) d -= 2 * pi;
    if (d > pi) d = 2 * pi - d;
  } else {
    while (d <= -2 * pi) d += 2 * pi;
    if (d < -pi) d += 2 * pi;
  }
  return d;
}

// A hue for an unsaturated end of magnitude `unsaturated_m`, interpolating from `saturated`.
double adjusted_hue(const Rgb& saturated, double unsaturated_m) {
  const double m = saturated[0], s = saturated[1], h = saturated[2];
  if (m >= unsaturated_m - 0.1) return h;
  const double spin = s * std::sqrt(unsaturated_m * unsaturated_m - m * m) / (m * std::sin(s));
  return h > -0.3 * std::numbers::pi ? h + spin : h - spin;
}

Rgb diverging(double s, const Rgb& a, const Rgb& b) {
  Rgb m1 = lab_to_msh(rgb_to_lab(a)), m2 = lab_to_msh(rgb_to_lab(b));
  // Two distinct saturated ends: white in between, each half interpolated to it.
  if (m1[1] > 0.05 && m2[1] > 0.05 && std::fabs(signed_angle_difference(m1[2], m2[2])) > 0.33 * std::numbers::pi) {
    const double mid = std::max({m1[0], m2[0], 88.0});
    if (s < 0.5) {
      m2 = {mid, 0, 0};
      s = 2 * s;
    } else {
      m1 = {mid, 0, 0};
      s = 2 * s - 1;
    }
  }
  if (m1[1] < 0.05 && m2[1] > 0.05) m1[2] = adjusted_hue(m2, m1[0]);
  else if (m2[1] < 0.05 && m1[1] > 0.05) m2[2] = adjusted_hue(m1, m2[0]);
  const Rgb m = {(1 - s) * m1[0] + s * m2[0], (1 - s) * m1[1] + s * m2[1],
                 m1[2] + s * signed_angle_difference(m2[2], m1[2])};
  return lab_to_rgb(msh_to_lab(m));
}

Rgb mix(const Rgb& a, const Rgb& b, double s) {
  return {(1 - s) * a[0] + s * b[0], (1 - s) * a[1] + s * b[1], (1 - s) * a[2] + s * b[2]};
}

// The colour a fraction `s` of the way from node colour `a` to `b` (midpoint 0.5, sharpness 0).
Rgb interpolate_color(PresetColorSpace space, bool hsv_wrap, const Rgb& a, const Rgb& b, double s) {
  switch (space) {
    case PresetColorSpace::rgb: return mix(a, b, s);
    case PresetColorSpace::step: return b;
    case PresetColorSpace::hsv: {
      Rgb h1 = rgb_to_hsv(a), h2 = rgb_to_hsv(b);
      if (hsv_wrap && std::fabs(h1[0] - h2[0]) > 0.5) (h1[0] > h2[0] ? h1[0] : h2[0]) -= 1;
      Rgb h = mix(h1, h2, s);
      if (h[0] < 0) h[0] += 1;
      return hsv_to_rgb(h);
    }
    case PresetColorSpace::lab: return lab_to_rgb(mix(rgb_to_lab(a), rgb_to_lab(b), s));
    case PresetColorSpace::diverging: return diverging(s, a, b);
  }
  return a;
}

// vtkPiecewiseFunction's value a fraction `s` of the way from node value y1 to y2, with node 1's
// midpoint and sharpness.
double shaped_opacity(double y1, double y2, double midpoint, double sharpness, double s) {
  midpoint = std::clamp(midpoint, 1e-5, 1 - 1e-5);
  s = s < midpoint ? 0.5 * s / midpoint : 0.5 + 0.5 * (s - midpoint) / (1 - midpoint);
  // Above 0.99: a step at the midpoint, as documented and as VTK 9.2 (ParaView 5.11) computes it.
  // (VTK's master since 2024 falls through to the Hermite curve there, a near step.)
  if (sharpness > 0.99) return s < 0.5 ? y1 : y2;
  if (sharpness < 0.01) return (1 - s) * y1 + s * y2;
  // A Hermite curve with both end slopes (1 - sharpness)(y2 - y1), its parameter pushed
  // towards the ends.
  if (s < 0.5) s = 0.5 * std::pow(2 * s, 1 + 10 * sharpness);
  else if (s > 0.5) s = 1 - 0.5 * std::pow(2 * (1 - s), 1 + 10 * sharpness);
  const double ss = s * s, sss = ss * s;
  const double t = (1 - sharpness) * (y2 - y1);
  const double v = (2 * sss - 3 * ss + 1) * y1 + (-2 * sss + 3 * ss) * y2 + (sss - 2 * ss + s) * t + (sss - ss) * t;
  return std::clamp(v, std::min(y1, y2), std::max(y1, y2));
}

// ---- sampling into piecewise-linear points ---------------------------------------------------

constexpr double kTolerance = 0.2 / 255;  // largest error of the linear pieces, any channel
constexpr int kMaxDepth = 14;

template <std::size_t N>
using Sample = std::array<double, N>;

template <std::size_t N>
double distance(const Sample<N>& a, const Sample<N>& b) {
  double d = 0;
  for (std::size_t k = 0; k < N; ++k) d = std::max(d, std::fabs(a[k] - b[k]));
  return d;
}

// Appends (t, value) points over s in (sa, sb] of a segment whose s maps to t = t0 + s * width,
// splitting until the straight line between points is within kTolerance of `f`.
template <std::size_t N>
void refine(const std::function<Sample<N>(double)>& f, double t0, double width, double sa, const Sample<N>& va,
            double sb, const Sample<N>& vb, int depth, std::vector<std::array<double, N + 1>>& out) {
  bool close = depth >= kMaxDepth;
  if (!close) {
    close = true;
    for (const double q : {0.25, 0.5, 0.75}) {
      Sample<N> line;
      for (std::size_t k = 0; k < N; ++k) line[k] = va[k] + q * (vb[k] - va[k]);
      if (distance(f(sa + q * (sb - sa)), line) > kTolerance) {
        close = false;
        break;
      }
    }
  }
  if (!close) {
    const double sm = 0.5 * (sa + sb);
    const Sample<N> vm = f(sm);
    refine(f, t0, width, sa, va, sm, vm, depth + 1, out);
    refine(f, t0, width, sm, vm, sb, vb, depth + 1, out);
    return;
  }
  std::array<double, N + 1> p{};
  p[0] = t0 + sb * width;
  for (std::size_t k = 0; k < N; ++k) p[k + 1] = vb[k];
  if (p[0] > out.back()[0]) out.push_back(p);
}

// Piecewise-linear points in t = (x - x_first) / (x_last - x_first) for a curve with nodes at
// `xs`: `value(i, s)` is the curve a fraction s into segment i (from node i to i + 1), `start` its
// value at the first node, `breaks(i)` a place in (0, 1) where segment i has a kink (or 0).
template <std::size_t N>
std::vector<std::array<double, N + 1>> sample_curve(const std::vector<double>& xs, const Sample<N>& start,
                                                    const std::function<Sample<N>(std::size_t, double)>& value,
                                                    const std::function<double(std::size_t)>& breaks) {
  std::vector<std::array<double, N + 1>> out;
  std::array<double, N + 1> first{};
  for (std::size_t k = 0; k < N; ++k) first[k + 1] = start[k];
  out.push_back(first);
  const double span = xs.back() - xs.front();
  if (!(span > 0)) return out;
  for (std::size_t i = 0; i + 1 < xs.size(); ++i) {
    if (!(xs[i + 1] > xs[i])) continue;  // a repeated x: the next segment starts with a jump
    const double t0 = (xs[i] - xs.front()) / span, width = (xs[i + 1] - xs[i]) / span;
    const std::function<Sample<N>(double)> f = [&](double s) { return value(i, s); };
    const Sample<N> v0 = f(0);
    Sample<N> last;
    for (std::size_t k = 0; k < N; ++k) last[k] = out.back()[k + 1];
    if (distance(v0, last) > 1e-12) {  // a jump just after the node
      std::array<double, N + 1> p{};
      p[0] = t0 + std::min(1e-7, width / 65536);
      for (std::size_t k = 0; k < N; ++k) p[k + 1] = v0[k];
      if (p[0] > out.back()[0]) out.push_back(p);
    }
    const double b = breaks(i);
    if (b > 0 && b < 1) {
      const Sample<N> vb = f(b);
      refine<N>(f, t0, width, 0, v0, b, vb, 0, out);
      refine<N>(f, t0, width, b, vb, 1, f(1), 0, out);
    } else {
      refine<N>(f, t0, width, 0, v0, 1, f(1), 0, out);
    }
  }
  return out;
}

// ---- parsing ------------------------------------------------------------------------------

double number(const json& j, const std::string& what, const std::string& where) {
  if (!j.is_number()) fail(what, where + " must be a number");
  const double v = j.get<double>();
  if (!std::isfinite(v)) fail(what, where + " must be finite");
  return v;
}

json parse_json(std::string_view text, const std::string& what) {
  try {
    return json::parse(text);
  } catch (const json::exception& e) {
    fail(what, "not valid JSON (" + std::string(e.what()).substr(0, 120) + ")");
  }
}

std::string preset_name(const json& p) {
  return p.is_object() && p.contains("Name") && p["Name"].is_string() ? p["Name"].get<std::string>() : "";
}

// The presets of a file's JSON: the array's objects, or the one object.
std::vector<const json*> preset_objects(const json& j, const std::string& what) {
  std::vector<const json*> list;
  if (j.is_object()) {
    list.push_back(&j);
  } else if (j.is_array()) {
    if (j.empty()) fail(what, "an empty array holds no ParaView preset");
    for (std::size_t i = 0; i < j.size(); ++i) {
      if (!j[i].is_object()) fail(what, "preset [" + std::to_string(i) + "] is not a JSON object");
      list.push_back(&j[i]);
    }
  } else {
    fail(what, "a ParaView preset file must hold a JSON array of presets or one preset object");
  }
  return list;
}

const json& choose_preset(const json& j, const std::string& name, const std::string& what) {
  const std::vector<const json*> list = preset_objects(j, what);
  if (name.empty()) return *list.front();
  std::string names;
  for (const json* p : list) {
    if (preset_name(*p) == name) return *p;
    names += (names.empty() ? "\"" : ", \"") + preset_name(*p) + "\"";
  }
  fail(what, "no preset named \"" + name + "\" (the file has " + names + ")");
}

// Groups of four numbers, with the two middle-or-last channel ranges checked per field.
std::vector<std::array<double, 4>> quads(const json& p, const std::string& key, const std::string& what) {
  const json& a = p[key];
  if (!a.is_array() || a.empty() || a.size() % 4 != 0)
    fail(what, "\"" + key + "\" must be a non-empty array of numbers, four per point");
  std::vector<std::array<double, 4>> out;
  for (std::size_t i = 0; i < a.size(); i += 4) {
    std::array<double, 4> q{};
    for (std::size_t k = 0; k < 4; ++k) q[k] = number(a[i + k], what, "\"" + key + "\"[" + std::to_string(i + k) + "]");
    const std::string where = "\"" + key + "\" point " + std::to_string(i / 4);
    for (std::size_t k = 1; k < 4; ++k)
      if (q[k] < 0 || q[k] > 1) fail(what, where + " has a number outside [0, 1]");
    if (!out.empty() && q[0] < out.back()[0]) fail(what, "\"" + key + "\" x values must not decrease (at " + where + ")");
    out.push_back(q);
  }
  if (out.size() > 1 && !(out.back()[0] > out.front()[0]))
    fail(what, "\"" + key + "\" x values must span a range (the last greater than the first)");
  return out;
}

PresetColorSpace color_space_of(const json& p, const std::string& what) {
  if (!p.contains("ColorSpace")) return PresetColorSpace::diverging;  // a new ParaView colour map's
  if (!p["ColorSpace"].is_string()) fail(what, "\"ColorSpace\" must be a string");
  const std::string s = p["ColorSpace"].get<std::string>();
  if (s == "HSV") return PresetColorSpace::hsv;
  if (s == "Lab") return PresetColorSpace::lab;
  if (s == "Diverging") return PresetColorSpace::diverging;
  if (s == "Step") return PresetColorSpace::step;
  if (s == "Lab/CIEDE2000") fail(what, "ColorSpace \"Lab/CIEDE2000\" is not supported (RGB, HSV, Lab, Diverging, Step)");
  return PresetColorSpace::rgb;  // "RGB", and what ParaView makes of a name it does not know
}

ParaViewPreset preset_from_json(const json& p, const std::string& what) {
  ParaViewPreset preset;
  preset.name = preset_name(p);
  const std::string where = preset.name.empty() ? what : what + " (preset \"" + preset.name + "\")";
  if (p.contains("Name") && !p["Name"].is_string()) fail(where, "\"Name\" must be a string");
  if (!p.contains("RGBPoints")) {
    if (p.contains("IndexedColors"))
      fail(where, "a categorical preset (IndexedColors) cannot colour a volume; give one with \"RGBPoints\"");
    fail(where, "missing \"RGBPoints\"");
  }
  if (p.contains("UseLogScale") && p["UseLogScale"] != false && p["UseLogScale"] != 0)
    fail(where, "log-scaled presets (\"UseLogScale\") are not supported");
  preset.color_space = color_space_of(p, where);
  if (p.contains("HSVWrap")) {
    const json& w = p["HSVWrap"];
    if (!w.is_boolean() && !w.is_number_integer()) fail(where, "\"HSVWrap\" must be 0 or 1");
    preset.hsv_wrap = w.is_boolean() ? w.get<bool>() : w.get<long long>() != 0;
  }
  preset.rgb_points = quads(p, "RGBPoints", where);
  if (p.contains("Points")) preset.opacity_points = quads(p, "Points", where);
  if (p.contains("NanColor")) {
    const json& n = p["NanColor"];
    if (!n.is_array() || n.size() != 3) fail(where, "\"NanColor\" must be [r, g, b]");
    Rgb c;
    for (std::size_t k = 0; k < 3; ++k) {
      c[k] = number(n[k], where, "\"NanColor\"[" + std::to_string(k) + "]");
      if (c[k] < 0 || c[k] > 1) fail(where, "\"NanColor\" has a channel outside [0, 1]");
    }
    preset.nan_color = c;
  }
  return preset;
}

Rgb node_rgb(const std::array<double, 4>& n) { return {n[1], n[2], n[3]}; }

double clamp01(double v) { return std::clamp(v, 0.0, 1.0); }

}  // namespace

std::array<double, 3> ParaViewPreset::color_at(double x) const {
  const auto& n = rgb_points;
  if (n.empty()) return {0, 0, 0};
  if (x > n.back()[0]) return node_rgb(n.back());
  // The first node at or after x ends the segment, as vtkColorTransferFunction looks it up.
  const auto it = std::lower_bound(n.begin(), n.end(), x, [](const std::array<double, 4>& p, double v) { return p[0] < v; });
  if (it == n.begin()) return node_rgb(n.front());
  const auto& a = *(it - 1);
  const auto& b = *it;
  const double s = b[0] != a[0] ? (x - a[0]) / (b[0] - a[0]) : 0.0;
  return interpolate_color(color_space, hsv_wrap, node_rgb(a), node_rgb(b), s);
}

double ParaViewPreset::opacity_at(double x) const {
  const auto& n = opacity_points;
  if (n.empty()) return 0;
  // The first node after x ends the segment, as vtkPiecewiseFunction looks it up.
  const auto up = std::upper_bound(n.begin(), n.end(), x, [](double v, const std::array<double, 4>& p) { return v < p[0]; });
  if (up == n.end()) return n.back()[1];
  if (up == n.begin()) return n.front()[1];
  const auto& a = *(up - 1);
  const auto& b = *up;
  return shaped_opacity(a[1], b[1], a[2], a[3], (x - a[0]) / (b[0] - a[0]));
}

bool is_paraview_preset_text(std::string_view json_text) {
  const json j = json::parse(json_text, nullptr, false);
  return j.is_array() || (j.is_object() && j.contains("RGBPoints"));
}

std::vector<std::string> paraview_preset_names(std::string_view json_text, const std::string& what) {
  std::vector<std::string> names;
  const json j = parse_json(json_text, what);
  for (const json* p : preset_objects(j, what)) names.push_back(preset_name(*p));
  return names;
}

ParaViewPreset parse_paraview_preset(std::string_view json_text, const std::string& name, const std::string& what) {
  const json j = parse_json(json_text, what);
  return preset_from_json(choose_preset(j, name, what), what);
}

std::string paraview_preset_text(std::string_view json_text, const std::string& name, const std::string& what) {
  const json j = parse_json(json_text, what);
  const json& p = choose_preset(j, name, what);
  (void)preset_from_json(p, what);
  return p.dump();
}

TransferFunction paraview_transfer_function(const ParaViewPreset& preset) {
  TransferFunction tf;
  tf.normalized = true;
  tf.name = preset.name;
  tf.nan_color = preset.nan_color;

  std::vector<double> xs;
  for (const auto& p : preset.rgb_points) xs.push_back(p[0]);
  const auto color_value = [&](std::size_t i, double s) -> Sample<3> {
    const Rgb c = interpolate_color(preset.color_space, preset.hsv_wrap, node_rgb(preset.rgb_points[i]),
                                    node_rgb(preset.rgb_points[i + 1]), s);
    return {clamp01(c[0]), clamp01(c[1]), clamp01(c[2])};
  };
  const auto color_breaks = [&](std::size_t) { return preset.color_space == PresetColorSpace::diverging ? 0.5 : 0.0; };
  const Rgb first = node_rgb(preset.rgb_points.front());
  tf.color = sample_curve<3>(xs, {first[0], first[1], first[2]}, color_value, color_breaks);

  // No "Points": a new ParaView opacity map, (0, 0) to (1, 1), midpoint 0.5, sharpness 0.
  const std::vector<std::array<double, 4>> ramp = {{0, 0, 0.5, 0}, {1, 1, 0.5, 0}};
  const auto& op = preset.opacity_points.empty() ? ramp : preset.opacity_points;
  xs.clear();
  for (const auto& p : op) xs.push_back(p[0]);
  const auto opacity_value = [&](std::size_t i, double s) -> Sample<1> {
    return {clamp01(shaped_opacity(op[i][1], op[i + 1][1], op[i][2], op[i][3], s))};
  };
  const auto opacity_breaks = [&](std::size_t i) {
    const bool linear = op[i][2] == 0.5 && op[i][3] < 0.01;
    return linear ? 0.0 : std::clamp(op[i][2], 1e-5, 1 - 1e-5);
  };
  tf.opacity = sample_curve<1>(xs, {op.front()[1]}, opacity_value, opacity_breaks);
  return tf;
}

std::string paraview_preset_json(const TransferFunction& tf, const std::string& name, double lo, double hi) {
  if (!std::isfinite(lo) || !std::isfinite(hi) || !(lo < hi))
    throw std::invalid_argument("ParaView preset \"" + name + "\": the value range must have lo < hi, both finite");
  // Each curve's value at its points inside (lo, hi), with points at lo and hi added: ParaView
  // rescales each curve from its own ends, so both must end at lo and hi.
  const auto value_of = [&](double p) { return tf.normalized ? lo + p * (hi - lo) : p; };
  std::vector<double> color_x = {lo, hi}, opacity_x = {lo, hi};
  for (const auto& p : tf.color) color_x.push_back(value_of(p[0]));
  for (const auto& p : tf.opacity) opacity_x.push_back(value_of(p[0]));
  const auto inside = [&](std::vector<double>& xs) {
    std::erase_if(xs, [&](double x) { return x < lo || x > hi; });
    std::sort(xs.begin(), xs.end());
    xs.erase(std::unique(xs.begin(), xs.end()), xs.end());
  };
  inside(color_x);
  inside(opacity_x);
  json rgb = json::array(), opacity = json::array();
  for (const double x : color_x) {
    const auto c = tf.evaluate(x, lo, hi);
    for (const double v : {x, c[0], c[1], c[2]}) rgb.push_back(v);
  }
  for (const double x : opacity_x)
    for (const double v : {x, tf.evaluate(x, lo, hi)[3], 0.5, 0.0}) opacity.push_back(v);
  json preset = {{"Name", name}, {"ColorSpace", "RGB"}, {"RGBPoints", rgb}, {"Points", opacity}};
  if (tf.nan_color) preset["NanColor"] = *tf.nan_color;
  return json::array({preset}).dump(1) + "\n";
}

}  // namespace sortlast
