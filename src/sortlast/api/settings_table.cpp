// The Renderer's settings table (render.hpp's settings_table): the compositing options' rows
// (option_table.cpp), then one row per rendering field of RenderSettings, its help and its check.
#include <string>
#include <vector>

#include "sortlast/api/setting_rows.hpp"
#include "sortlast/render.hpp"
#include "sortlast/render/raycast.hpp"

namespace sortlast::api {
namespace {

using rows::Row;
using S = RenderSettings;

constexpr const char* kRenderers[] = {"simd", "scalar"};
constexpr const char* kSplits[] = {"views", "longest"};
constexpr const char* kFormats[] = {"rgba32", "ga64", "ga32", "rgba8"};
#define SORTLAST_WORDS(array) rows::listed<array, std::size(array)>, rows::one_of<array, std::size(array)>

void step_check(double v, std::string_view spelled) { rows::require(v > 0 && v <= 100, spelled, "must be in (0, 100]"); }
void termination_check(double v, std::string_view spelled) {
  rows::require(v > 0 && v <= 1, spelled, "must be in (0, 1]");
}
void threads_check(double v, std::string_view spelled) {
  rows::require(v >= 0 && v <= kMaxRenderThreads, spelled,
                "must be in 0.." + std::to_string(kMaxRenderThreads) + " (0: the rank's share of its node)");
}

void range_check(const std::vector<double>& v, std::string_view spelled) {
  rows::require(v.empty() || (v.size() == 2 && v[0] < v[1]), spelled, "takes two numbers lo,hi with lo < hi");
}
void gradient_opacity_check(const std::vector<double>& v, std::string_view spelled) {
  rows::require(v.size() % 2 == 0, spelled, "takes pairs g,a (gradient magnitude, opacity factor)");
  for (std::size_t i = 0; i < v.size(); i += 2) {
    rows::require(v[i] >= 0, spelled, "takes gradient magnitudes >= 0");
    rows::require(i == 0 || v[i] > v[i - 2], spelled, "takes increasing gradient magnitudes");
    rows::require(v[i + 1] >= 0 && v[i + 1] <= 1, spelled, "takes opacity factors in 0..1");
  }
}
void clip_box_check(const std::vector<double>& v, std::string_view spelled) {
  rows::require(v.empty() || v.size() == 6, spelled, "takes six numbers x0,x1,y0,y1,z0,z1");
  for (std::size_t a = 0; a < v.size(); a += 2) rows::require(v[a] <= v[a + 1], spelled, "takes each lower bound <= its upper bound");
}
void clip_planes_check(const std::vector<double>& v, std::string_view spelled) {
  rows::require(v.size() % 4 == 0 && v.size() <= 24, spelled, "takes nx,ny,nz,d per plane, up to six planes");
  for (std::size_t i = 0; i < v.size(); i += 4)
    rows::require(v[i] != 0 || v[i + 1] != 0 || v[i + 2] != 0, spelled, "takes planes with a non-zero normal");
}

const std::vector<Row<S>>& rendering_table() {
  using T = SettingType;
  static const std::vector<Row<S>> rows = {
      {{"format", T::word, "pixel format while compositing: rgba32, ga64, ga32 or rgba8", false, true}, &S::format,
       SORTLAST_WORDS(kFormats)},
      {{"skip_empty_ranks", T::flag, "ranks whose subimage is blank sit compositing out", false, true},
       &S::skip_empty_ranks},
      {{"step", T::number, "sample distance as a fraction of the smallest voxel spacing, in (0, 100]", false, true},
       &S::step, nullptr, nullptr, step_check},
      {{"termination", T::number,
        "a ray stops in a brick once its opacity there reaches this, in (0, 1] (VTK's fixed-point caster: 0.9922)",
        false, true},
       &S::termination, nullptr, nullptr, termination_check},
      {{"renderer", T::word, "simd (packets of samples on the CPU's widest instruction set) or scalar (the reference)",
        false, true},
       &S::renderer, SORTLAST_WORDS(kRenderers)},
      {{"compact_memory", T::flag,
        "shade from the voxels alone, without per-voxel gradient records: slower, 8 bytes a voxel smaller", false,
        true},
       &S::compact_memory},
      {{"threads", T::integer, "ray-casting threads per rank (0: the rank's share of its node's cores)", false, true},
       &S::threads, nullptr, nullptr, threads_check},
      {{"split", T::word,
        "how a volume the ranks read is cut into bricks: views (on the planes the frames' rays cross least) or "
        "longest (the longest axis)",
        false, false},
       &S::split, SORTLAST_WORDS(kSplits)},
      {{"shading", T::flag, "headlight shading, for a transfer function given as points", false, true}, &S::shading},
      {{"range", T::numbers,
        "lo,hi: the values a normalized transfer function or a ParaView preset spans (empty: the data's range; "
        "of a series, its first step's)",
        false, true},
       &S::range, nullptr, nullptr, nullptr, range_check},
      {{"gradient_opacity", T::numbers,
        "g0,a0,g1,a1,...: opacity times a piecewise-linear function of the gradient magnitude, in value units per "
        "unit length (empty: 1, off)",
        false, true},
       &S::gradient_opacity, nullptr, nullptr, nullptr, gradient_opacity_check},
      {{"clip_box", T::numbers,
        "x0,x1,y0,y1,z0,z1: render only what lies inside, in the data's coordinates (origin + voxel * spacing, as "
        "--stats reports the bounds; empty: none)",
        false, true},
       &S::clip_box, nullptr, nullptr, nullptr, clip_box_check},
      {{"clip_planes", T::numbers,
        "nx,ny,nz,d per plane, up to six (--clip-plane once a plane): render only where nx*x + ny*y + nz*z <= d, in "
        "the data's coordinates (empty: none)",
        false, true},
       &S::clip_planes, nullptr, nullptr, nullptr, clip_planes_check},
      {{"legend", T::flag, "a colour bar with the range's values, drawn into the final image", false, true},
       &S::legend},
  };
  return rows;
}
#undef SORTLAST_WORDS

const Row<S>* rendering_row(std::string_view name) { return rows::find<S>(rendering_table(), name); }

bool is_option(std::string_view name) {
  for (const SettingInfo& info : options_table())
    if (info.name == name) return true;
  return false;
}

}  // namespace

std::span<const SettingInfo> settings_table() {
  static const std::vector<SettingInfo> infos = [] {
    std::vector<SettingInfo> v(options_table().begin(), options_table().end());
    for (const Row<S>& r : rendering_table()) v.push_back(r.info);
    return v;
  }();
  return infos;
}

const SettingInfo& setting_info(std::string_view name) {
  for (const SettingInfo& info : settings_table())
    if (info.name == name) return info;
  throw Error("unknown setting '" + std::string(name) + "'");
}

std::vector<std::string> setting_choices(std::string_view name) {
  if (is_option(name)) return option_choices(name);
  const Row<S>& r = *rendering_row(setting_info(name).name);
  return r.choices ? r.choices() : std::vector<std::string>{};
}

std::string setting_text(const RenderSettings& s, std::string_view name) {
  if (is_option(name)) return option_text(options_of(s), name);
  return rows::text_of(*rendering_row(setting_info(name).name), s);
}

void set_setting(RenderSettings& s, std::string_view name, std::string_view text, std::string_view spelled) {
  if (is_option(name)) {
    Options o = options_of(s);
    set_option(o, name, text, spelled);
    s = with_options(std::move(s), o);
    return;
  }
  rows::set_from_text(*rendering_row(setting_info(name).name), s, text, spelled);
}

Options options_of(const RenderSettings& s) {
  Options o;
  o.method = s.method;
  o.parts = s.parts;
  o.background = s.background;
  o.remainder = s.remainder;
  o.radix = s.radix;
  o.wire = s.wire;
  o.rounding = s.rounding;
  return o;
}

RenderSettings with_options(RenderSettings s, const Options& o) {
  s.method = o.method;
  s.parts = o.parts;
  s.background = o.background;
  s.remainder = o.remainder;
  s.radix = o.radix;
  s.wire = o.wire;
  s.rounding = o.rounding;
  return s;
}

}  // namespace sortlast::api
