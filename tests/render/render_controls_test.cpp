// The render controls of RenderOptions, in both renderers: gradient opacity (against ramps whose
// gradient is known exactly, flat volumes, bricks and the SIMD renderer against the scalar one),
// clip planes (what a clip box blanks and what it leaves, bricks clipped away) and a fixed value
// range for normalized transfer functions (against the rescaled transfer function).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "render_helpers.hpp"
#include "sortlast/render/camera.hpp"
#include "sortlast/render/raycast.hpp"
#include "sortlast/render/raycast_simd.hpp"
#include "sortlast/render/transfer_function.hpp"
#include "sortlast/volume/synthetic.hpp"

namespace sortlast {
namespace {

using test::max_difference;

constexpr double kTolerance = 1.0 / 255;
constexpr Renderer kRenderers[] = {Renderer::scalar, Renderer::simd};

const char* name_of(Renderer r) { return r == Renderer::scalar ? "scalar" : "simd"; }

RenderOptions options_for(Renderer renderer) {
  RenderOptions o;
  o.renderer = renderer;
  return o;
}

TransferFunction preset(const char* name) { return parse_transfer_function(transfer_function_text(name), name); }

TransferFunction tf_from(const std::string& json) { return parse_transfer_function(json, "test"); }

// Runs `check` once on every instruction set the SIMD renderer can run on here.
template <class F>
void on_every_target(F check) {
  for (const std::string& target : simd_targets()) {
    SCOPED_TRACE("SIMD target " + target);
    force_simd_target_for_testing(target);
    check();
  }
  force_simd_target_for_testing("");
}

const std::vector<ViewSpec>& views() {
  static const std::vector<ViewSpec> v = {{0, 0, 1, false}, {30, 20, 1.3, false}, {-135, -50, 1, true},
                                          {200, -35, 1.3, true}};
  return v;
}

// A Marschner-Lobb field scaled onto [lo, hi] and rounded (integer types hold it exactly).
Volume quantised(const Dims3& dims, double lo, double hi) {
  Volume v = make_marschner_lobb(dims);
  v.spacing = {1.0, 1.2, 0.9};
  const float vmin = v.min_value, vmax = v.max_value;
  for (float& x : v.voxels) x = static_cast<float>(std::lround(lo + (hi - lo) * (x - vmin) / (vmax - vmin)));
  update_value_range(v);
  return v;
}

// `volume` as one brick whose voxels are stored as T (the volume's values must be T's).
template <StoredVoxel T>
Brick brick_as(const Volume& volume, const Box3& owned) {
  Brick b = extract_brick(volume, owned);
  if constexpr (!std::is_same_v<T, float>) {
    const std::vector<float> values = b.voxels.to_floats();
    std::vector<T> stored(values.size());
    for (std::size_t i = 0; i < values.size(); ++i) stored[i] = static_cast<T>(std::lround(values[i]));
    b.voxels = VoxelArray(std::move(stored));
  }
  return b;
}

// The one-brick images of `v` (stored as T) by the scalar and the SIMD renderer with `options`:
// their largest difference.
template <StoredVoxel T>
double scalar_against_simd(const Volume& v, const TransferFunction& tf, const Camera& cam, RenderOptions options) {
  const Brick brick = brick_as<T>(v, KdTree::build(v.dims, 1, v.spacing).brick(0));
  options.renderer = Renderer::scalar;
  const Image<RGBA32> scalar = render_brick(brick, volume_info(v), tf, cam, options);
  options.renderer = Renderer::simd;
  const Image<RGBA32> simd = render_brick(brick, volume_info(v), tf, cam, options);
  EXPECT_GT(count_nonblank(scalar), 20);
  return max_difference(scalar, simd);
}

// ---------------------------------------------------------------------------------------------
// Gradient opacity

// A linear ramp v = sx x + sy y over the voxel indices, on `spacing`: its gradient is
// (sx / hx, sy / hy, 0) everywhere, central and one-sided differences alike.
Volume ramp(double sx, double sy, const Vec3d& spacing) {
  Volume v = make_constant({20, 18, 16}, 0.0f);
  v.spacing = spacing;
  for (std::int64_t z = 0; z < v.dims[2]; ++z)
    for (std::int64_t y = 0; y < v.dims[1]; ++y)
      for (std::int64_t x = 0; x < v.dims[0]; ++x)
        v.voxels[static_cast<std::size_t>(v.index(x, y, z))] = static_cast<float>(sx * static_cast<double>(x) + sy * static_cast<double>(y));
  update_value_range(v);
  return v;
}

std::string constant_tf_json(double opacity, bool shaded) {
  return R"({"opacity": [[0, )" + std::to_string(opacity) + R"(]], "color": [[0, 0.2, 0.6, 1.0]])" +
         (shaded ? R"(, "shading": {"ambient": 0.3, "diffuse": 0.7})" : "") + "}";
}

RenderOptions with_gradient_opacity(Renderer renderer, std::vector<std::array<double, 2>> points) {
  RenderOptions o = options_for(renderer);
  o.gradient_opacity = std::move(points);
  return o;
}

// On a ramp of gradient magnitude G: a factor of 0.5 at G gives the image of the transfer
// function with half the opacity per unit (the factor applies before the step correction); a
// factor of 1 at G the image without gradient opacity; 0 at G a blank image. The spacing
// differs per axis, so the gradient is only G when each axis is divided by its own spacing.
TEST(GradientOpacity, RampOfKnownGradient) {
  const Volume v = ramp(2, 3, {0.5, 1.5, 1.0});
  const double g = std::sqrt(4.0 * 4.0 + 2.0 * 2.0);  // (2 / 0.5, 3 / 1.5, 0)
  const Camera cam = make_camera(views()[1], VolumeFrame{v.dims, v.spacing}, 40, 36);
  for (const bool shaded : {false, true})
    for (const Renderer r : kRenderers) {
      SCOPED_TRACE(std::string(name_of(r)) + (shaded ? ", shaded" : ""));
      const TransferFunction tf = tf_from(constant_tf_json(0.1, shaded));
      const Image<RGBA32> plain = render_volume(v, tf, cam, options_for(r));
      ASSERT_GT(count_nonblank(plain), 500);
      const Image<RGBA32> halved = render_volume(v, tf_from(constant_tf_json(0.05, shaded)), cam, options_for(r));
      const Image<RGBA32> half = render_volume(v, tf, cam, with_gradient_opacity(r, {{0, 0}, {2 * g, 1}}));
      EXPECT_LE(max_difference(half, halved), 1e-5);
      EXPECT_GT(max_difference(half, plain), 0.05);
      const Image<RGBA32> kept = render_volume(v, tf, cam, with_gradient_opacity(r, {{0.9 * g, 0}, {0.95 * g, 1}}));
      EXPECT_LE(max_difference(kept, plain), 1e-5);
      const Image<RGBA32> gone = render_volume(v, tf, cam, with_gradient_opacity(r, {{1.05 * g, 0}, {1.1 * g, 1}}));
      EXPECT_EQ(count_nonblank(gone), 0);
    }
}

// A scaled file's gradients go through its slope: the ramp stored as uint8 with slope 0.5 has
// half the raw gradient in value units.
TEST(GradientOpacity, ScaledVoxelsUseTheValueUnits) {
  const Volume raw = ramp(2, 3, {0.5, 1.5, 1.0});
  const VoxelScaling scaling{0.5, 10};
  Volume scaled = raw;
  for (float& x : scaled.voxels) x = static_cast<float>(scaling.intercept + scaling.slope * x);
  update_value_range(scaled);
  const double g = 0.5 * std::sqrt(4.0 * 4.0 + 2.0 * 2.0);
  Brick brick = extract_brick(raw, KdTree::build(raw.dims, 1, raw.spacing).brick(0));
  const std::vector<float> raw_values = brick.voxels.to_floats();
  std::vector<std::uint8_t> stored(raw_values.begin(), raw_values.end());
  brick.voxels = VoxelArray(std::move(stored), scaling);
  const Camera cam = make_camera(views()[1], VolumeFrame{raw.dims, raw.spacing}, 40, 36);
  for (const Renderer r : kRenderers) {
    SCOPED_TRACE(name_of(r));
    const TransferFunction tf = tf_from(constant_tf_json(0.1, true));
    const Image<RGBA32> halved =
        render_brick(brick, volume_info(scaled), tf_from(constant_tf_json(0.05, true)), cam, options_for(r));
    ASSERT_GT(count_nonblank(halved), 500);
    const Image<RGBA32> half =
        render_brick(brick, volume_info(scaled), tf, cam, with_gradient_opacity(r, {{0, 0}, {2 * g, 1}}));
    EXPECT_LE(max_difference(half, halved), 1e-5);
  }
}

// A factor of 1 everywhere changes nothing; in a volume of one value (no gradient) a factor of
// 0 at magnitude 0 leaves nothing; in a ball, it leaves the shell and removes the flat inside.
TEST(GradientOpacity, FlatInteriorsVanish) {
  const Volume ball = make_sphere({32, 32, 32});
  const TransferFunction tf = tf_from(R"({"domain": "normalized", "opacity": [[0, 0], [0.4, 0], [0.5, 0.1], [1, 0.1]]})");
  const Camera cam = make_camera({}, VolumeFrame{ball.dims, ball.spacing}, 32, 32);
  const Volume flat = make_constant({16, 16, 16}, 1.0f);
  const Camera flat_cam = make_camera({}, VolumeFrame{flat.dims, flat.spacing}, 16, 16);
  const TransferFunction flat_tf = tf_from(constant_tf_json(0.1, false));
  for (const Renderer r : kRenderers) {
    SCOPED_TRACE(name_of(r));
    const Image<RGBA32> plain = render_volume(ball, tf, cam, options_for(r));
    EXPECT_LE(max_difference(plain, render_volume(ball, tf, cam, with_gradient_opacity(r, {{0, 1}, {1e6, 1}}))), 1e-6);
    const Image<RGBA32> shells = render_volume(ball, tf, cam, with_gradient_opacity(r, {{0.02, 0}, {0.05, 1}}));
    const float centre_plain = plain.at(16, 16).c[3], centre_shells = shells.at(16, 16).c[3];
    EXPECT_GT(centre_plain, 0.8f);
    EXPECT_LT(centre_shells, 0.6f * centre_plain);
    EXPECT_GT(centre_shells, 0.05f);
    EXPECT_EQ(count_nonblank(shells), count_nonblank(plain));
    EXPECT_GT(count_nonblank(render_volume(flat, flat_tf, flat_cam, options_for(r))), 200);
    EXPECT_EQ(count_nonblank(render_volume(flat, flat_tf, flat_cam, with_gradient_opacity(r, {{0, 0}, {0.5, 1}}))), 0);
  }
}

// Points in units of the value range R: a factor from 0.1 to 1 over gradients 0 to 0.08 R.
std::vector<std::array<double, 2>> graded_points(double range) {
  return {{0, 0.1}, {0.02 * range, 0.4}, {0.08 * range, 1}};
}

template <StoredVoxel T>
void gradient_opacity_matches(const Volume& v) {
  RenderOptions o;
  o.gradient_opacity = graded_points(v.max_value - v.min_value);
  const TransferFunction unshaded = tf_from(R"({"domain": "normalized", "opacity": [[0, 0], [0.3, 0], [0.5, 0.6], [1, 0.9]]})");
  for (const TransferFunction& tf : {preset("cube"), preset("mri"), unshaded})
    for (const ViewSpec& view : views()) {
      const Camera cam = make_camera(view, VolumeFrame{v.dims, v.spacing}, 45, 39);
      EXPECT_LE(scalar_against_simd<T>(v, tf, cam, o), kTolerance) << "azimuth " << view.azimuth;
    }
}

// The SIMD renderer (voxel records or gradients per sample, shaded or not) against the scalar
// one, on every instruction set; the gradient opacity changes the image.
TEST(GradientOpacity, SimdMatchesTheScalarRenderer) {
  const Dims3 dims{37, 29, 26};
  const Volume bytes = quantised(dims, 0, 255);
  const Camera cam = make_camera(views()[1], VolumeFrame{dims, bytes.spacing}, 45, 39);
  const RenderOptions on = with_gradient_opacity(Renderer::scalar, graded_points(255));
  EXPECT_GT(max_difference(render_volume(bytes, preset("cube"), cam, on),
                           render_volume(bytes, preset("cube"), cam, options_for(Renderer::scalar))),
            0.05);
  on_every_target([&] {
    gradient_opacity_matches<float>(quantised(dims, 0, 1000));
    gradient_opacity_matches<std::uint8_t>(bytes);
    gradient_opacity_matches<std::int16_t>(quantised(dims, -1000, 3000));
  });
  RenderOptions records_off = on;
  records_off.renderer = Renderer::simd;
  records_off.voxel_records = false;
  EXPECT_LE(scalar_against_simd<std::uint8_t>(bytes, preset("cube"), cam, records_off), kTolerance);
}

// P = 1 against 2..8 bricks with gradient opacity: the gradients are the same numbers on every
// brick, so the composite is the one-brick image.
TEST(GradientOpacity, BricksComposeToTheOneBrickImage) {
  const Volume v = quantised({33, 29, 25}, 0, 255);
  for (const Renderer r : kRenderers) {
    SCOPED_TRACE(name_of(r));
    const RenderOptions o = with_gradient_opacity(r, graded_points(255));
    for (const ViewSpec& view : {views()[1], views()[2]}) {
      const Camera cam = make_camera(view, VolumeFrame{v.dims, v.spacing}, 48, 40);
      const Image<RGBA32> one = render_volume(v, preset("cube"), cam, o);
      for (int count : {2, 3, 5, 8})
        EXPECT_LE(max_difference(one, test::render_in_bricks(v, count, preset("cube"), cam, false, o)), kTolerance)
            << count << " bricks";
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Clip planes

// The parameter interval of the line o + t d inside [lo, hi] (empty: t_in > t_out).
void line_in_box(const Vec3d& o, const Vec3d& d, const double lo[3], const double hi[3], double& t_in, double& t_out) {
  t_in = -std::numeric_limits<double>::infinity();
  t_out = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a) {
    if (d[a] == 0) {
      if (o[a] < lo[a] || o[a] > hi[a]) t_in = std::numeric_limits<double>::infinity();
      continue;
    }
    const double t1 = (lo[a] - o[a]) / d[a], t2 = (hi[a] - o[a]) / d[a];
    t_in = std::max(t_in, std::min(t1, t2));
    t_out = std::min(t_out, std::max(t1, t2));
  }
}

// The six planes of the box [lo, hi] (voxel coordinates).
std::vector<std::array<double, 4>> box_planes(const double lo[3], const double hi[3]) {
  std::vector<std::array<double, 4>> planes;
  for (int a = 0; a < 3; ++a) {
    std::array<double, 4> up{0, 0, 0, hi[a]}, down{0, 0, 0, -lo[a]};
    up[static_cast<std::size_t>(a)] = 1;
    down[static_cast<std::size_t>(a)] = -1;
    planes.push_back(up);
    planes.push_back(down);
  }
  return planes;
}

// Per pixel of `cam`: 1 when its ray's part in the domain lies wholly inside the clip box, -1
// when wholly outside, 0 when it crosses the box's faces (or misses the domain).
int ray_against_box(const Camera& cam, const VolumeFrame& frame, std::int64_t px, std::int64_t py,
                    const double lo[3], const double hi[3]) {
  Vec3d wo, wd;
  cam.ray(px, py, wo, wd);
  const Vec3d o = frame.to_voxel(wo), d = frame.direction_to_voxel(wd);
  const double dom_lo[3] = {0, 0, 0};
  const double dom_hi[3] = {static_cast<double>(frame.dims[0] - 1), static_cast<double>(frame.dims[1] - 1),
                            static_cast<double>(frame.dims[2] - 1)};
  double enter, exit, clip_in, clip_out;
  line_in_box(o, d, dom_lo, dom_hi, enter, exit);
  if (cam.perspective) enter = std::max(enter, 0.0);
  if (!(enter < exit)) return 0;
  line_in_box(o, d, lo, hi, clip_in, clip_out);
  const double margin = 1e-6 * (exit - enter);
  if (clip_in < enter - margin && clip_out > exit + margin) return 1;
  if (!(clip_in <= clip_out) || clip_out < enter - margin || clip_in > exit + margin) return -1;
  return 0;
}

// A clip box blanks every pixel whose ray lies wholly outside it and leaves every pixel whose
// ray stays inside it as it was, bit for bit: a clip moves no sample.
TEST(ClipPlanes, BoxBlanksOutsideAndLeavesInside) {
  const Volume v = quantised({33, 29, 25}, 0, 255);
  const VolumeFrame frame{v.dims, v.spacing};
  const double lo[3] = {-0.5, 4.5, 3.25}, hi[3] = {21.5, 40, 40};
  std::int64_t inside = 0, outside = 0;
  for (const Renderer r : kRenderers)
    for (const ViewSpec& view : views()) {
      SCOPED_TRACE(std::string(name_of(r)) + ", azimuth " + std::to_string(view.azimuth));
      const Camera cam = make_camera(view, frame, 56, 48);
      RenderOptions clipped = options_for(r);
      clipped.clip_planes = box_planes(lo, hi);
      const Image<RGBA32> plain = render_volume(v, preset("cube"), cam, options_for(r));
      const Image<RGBA32> cut = render_volume(v, preset("cube"), cam, clipped);
      EXPECT_GT(max_difference(plain, cut), 0.05);
      std::int64_t wrong = 0;
      for (std::int64_t py = 0; py < cam.height; ++py)
        for (std::int64_t px = 0; px < cam.width; ++px) {
          const int where = ray_against_box(cam, frame, px, py, lo, hi);
          const RGBA32 a = plain.at(px, py), b = cut.at(px, py);
          if (where == 1) {
            ++inside;
            wrong += a.c[0] != b.c[0] || a.c[1] != b.c[1] || a.c[2] != b.c[2] || a.c[3] != b.c[3];
          } else if (where == -1) {
            ++outside;
            wrong += b.c[3] != 0 || b.c[0] != 0;
          }
        }
      EXPECT_EQ(wrong, 0);
    }
  EXPECT_GT(inside, 500);
  EXPECT_GT(outside, 500);
}

// Seen face on along x, a box of constant density: the samples x = 0, 0.5, 1, ... that the
// planes keep are those at x <= 7.25 (15 samples, half a voxel each: 7.5 voxels of opacity)
// or at x >= 2.25 (2.5 to 15.5, 13.5 voxels): the lattice stays where it was.
TEST(ClipPlanes, KeepExactlyTheLatticeSamplesInside) {
  const Volume v = make_constant({17, 12, 9}, 1.0f);
  const double alpha = 0.05;
  const TransferFunction tf = tf_from(R"({"opacity": [[0, 0.05]], "color": [[0, 1, 1, 1]], "opacity_unit": 1})");
  const Camera cam = orthographic_camera({0, 0, 0}, {1, 0, 0}, {0, 0, 1}, 2.0, 1000, 9, 9);
  for (const Renderer r : kRenderers)
    for (const auto& [plane, voxels] : {std::pair{std::array<double, 4>{1, 0, 0, 7.25}, 7.5},
                                        std::pair{std::array<double, 4>{-1, 0, 0, -2.25}, 13.5}}) {
      SCOPED_TRACE(std::string(name_of(r)) + ", plane d = " + std::to_string(plane[3]));
      RenderOptions o = options_for(r);
      o.step = 0.5;
      o.termination = 1.0f;
      o.clip_planes = {plane};
      RenderStats stats;
      const Image<RGBA32> image = render_volume(v, tf, cam, o, &stats);
      for (std::int64_t y = 0; y < 9; ++y)
        for (std::int64_t x = 0; x < 9; ++x) EXPECT_NEAR(image.at(x, y).c[3], 1 - std::pow(1 - alpha, voxels), 1e-5);
      if (r == Renderer::scalar) {
        EXPECT_EQ(stats.samples, stats.rays * static_cast<std::int64_t>(2 * voxels));
      }
    }
}

// Bricks whose owned box lies beyond a clip plane cast no ray and no sample, and their
// projected rectangle is empty; the other bricks compose to the clipped one-brick image.
TEST(ClipPlanes, BricksClippedAwayCastNothing) {
  const Volume v = quantised({33, 29, 25}, 0, 255);
  const KdTree tree = KdTree::build(v.dims, 8, v.spacing);
  const Camera cam = make_camera(views()[1], VolumeFrame{v.dims, v.spacing}, 48, 40);
  for (const Renderer r : kRenderers) {
    SCOPED_TRACE(name_of(r));
    RenderOptions o = options_for(r);
    o.clip_planes = {{1, 0, 0, 13.5}, {0, 0.2, 1, 30}};
    int away = 0;
    for (int b = 0; b < 8; ++b) {
      RenderStats stats;
      const Box3& owned = tree.brick(b);
      const Image<RGBA32> image = render_brick(extract_brick(v, owned), volume_info(v), preset("cube"), cam, o, &stats);
      if (static_cast<double>(owned.lo[0]) > 13.5) {
        ++away;
        EXPECT_EQ(stats.rays, 0) << "brick " << b;
        EXPECT_EQ(stats.samples, 0) << "brick " << b;
        EXPECT_TRUE(stats.rect.empty()) << "brick " << b;
        EXPECT_EQ(count_nonblank(image), 0) << "brick " << b;
      } else {
        EXPECT_GT(stats.samples, 0) << "brick " << b;
      }
    }
    EXPECT_GE(away, 2);
    const Image<RGBA32> one = render_volume(v, preset("cube"), cam, o);
    for (int count : {2, 5, 8})
      EXPECT_LE(max_difference(one, test::render_in_bricks(v, count, preset("cube"), cam, false, o)), kTolerance)
          << count << " bricks";
  }
}

template <StoredVoxel T>
void clip_matches(const Volume& v, const RenderOptions& o) {
  for (const char* name : {"cube", "mri"})
    for (const ViewSpec& view : views()) {
      const Camera cam = make_camera(view, VolumeFrame{v.dims, v.spacing}, 45, 39);
      EXPECT_LE(scalar_against_simd<T>(v, preset(name), cam, o), kTolerance) << name << ", azimuth " << view.azimuth;
    }
}

// The SIMD renderer keeps the samples the scalar one keeps: an oblique plane and a box.
TEST(ClipPlanes, SimdMatchesTheScalarRenderer) {
  const Dims3 dims{37, 29, 26};
  const double lo[3] = {3.3, -1, 2}, hi[3] = {30, 22.7, 40};
  RenderOptions o;
  o.clip_planes = box_planes(lo, hi);
  o.clip_planes.push_back({1, 1, 0.5, 40});
  on_every_target([&] {
    clip_matches<float>(quantised(dims, 0, 1), o);
    clip_matches<std::uint8_t>(quantised(dims, 0, 255), o);
    clip_matches<std::int16_t>(quantised(dims, -1000, 3000), o);
  });
}

// ---------------------------------------------------------------------------------------------
// Value range

// The normalized transfer function `tf` spanning [r0, r1] rewritten to span the data's [d0, d1].
TransferFunction rescaled(TransferFunction tf, double r0, double r1, double d0, double d1) {
  const auto move = [&](double x) { return (r0 + x * (r1 - r0) - d0) / (d1 - d0); };
  for (auto& p : tf.opacity) p[0] = move(p[0]);
  for (auto& p : tf.color) p[0] = move(p[0]);
  return tf;
}

// A normalized transfer function over the data's own range is the image without a range; over
// a wider one, the image of the transfer function rescaled to it; a transfer function in value
// units ignores the range.
TEST(ValueRange, NormalizedTransferFunctionSpansTheRange) {
  const Volume v = quantised({37, 29, 26}, 0, 255);
  const Camera cam = make_camera(views()[1], VolumeFrame{v.dims, v.spacing}, 45, 39);
  const double d0 = v.min_value, d1 = v.max_value, r0 = -60, r1 = 400;
  const Volume ct = quantised({37, 29, 26}, -1000, 3000);
  for (const Renderer r : kRenderers) {
    SCOPED_TRACE(name_of(r));
    for (const char* name : {"cube", "mri"}) {
      const TransferFunction tf = preset(name);
      const Image<RGBA32> plain = render_volume(v, tf, cam, options_for(r));
      RenderOptions same = options_for(r), wide = options_for(r);
      same.value_range = {{d0, d1}};
      wide.value_range = {{r0, r1}};
      EXPECT_EQ(max_difference(plain, render_volume(v, tf, cam, same)), 0.0) << name;
      const Image<RGBA32> widened = render_volume(v, tf, cam, wide);
      EXPECT_GT(max_difference(plain, widened), 0.05) << name;
      EXPECT_LE(max_difference(widened, render_volume(v, rescaled(tf, r0, r1, d0, d1), cam, options_for(r))), 1e-5)
          << name;
    }
    RenderOptions ranged = options_for(r);
    ranged.value_range = {{-5000.0, 100.0}};
    EXPECT_EQ(max_difference(render_volume(ct, preset("ct-skin"), cam, options_for(r)),
                             render_volume(ct, preset("ct-skin"), cam, ranged)),
              0.0);
  }
}

// ---------------------------------------------------------------------------------------------
// Bad options

std::string error_of(const RenderOptions& o) {
  const Volume v = make_sphere({8, 8, 8});
  try {
    BrickRenderer(extract_brick(v, KdTree::build(v.dims, 1, v.spacing).brick(0)), volume_info(v), preset("cube"), o);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(RenderControls, BadOptionsAreRejectedByName) {
  RenderOptions o;
  o.gradient_opacity = {{0, 1}, {0, 0.5}};
  EXPECT_EQ(error_of(o), "gradient opacity: the gradients of the points must increase");
  o.gradient_opacity = {{0, 1.5}};
  EXPECT_NE(error_of(o).find("gradient opacity: point 0"), std::string::npos);
  o = {};
  o.clip_planes = {{0, 0, 0, 1}};
  EXPECT_NE(error_of(o).find("clip planes"), std::string::npos);
  o.clip_planes.assign(13, {1, 0, 0, 1});
  EXPECT_EQ(error_of(o), "clip planes: at most 12, not 13");
  o = {};
  o.value_range = {{1.0, 1.0}};
  EXPECT_EQ(error_of(o), "value range: needs finite lo < hi");
  o.value_range = {{0.0, std::numeric_limits<double>::infinity()}};
  EXPECT_EQ(error_of(o), "value range: needs finite lo < hi");
  o = {};
  o.gradient_opacity = {{0, 0}, {1, 1}};
  o.clip_planes = {{1, 0, 0, 3}};
  o.value_range = {{0.0, 2.0}};
  EXPECT_EQ(error_of(o), "");
}

}  // namespace
}  // namespace sortlast
