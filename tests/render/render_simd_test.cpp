// The SIMD renderer against the scalar one, its oracle: every stored voxel type, shaded and
// not, orthographic and perspective, on every instruction set compiled in and supported here,
// in 1 to 16 bricks, with 1, 2 and 7 threads: within 1/255 of the scalar image, and bit for bit
// the same image for any thread count. The real heads (CT skin and bone, MRI, a perspective
// view) are checked when $SORTLAST_DATA holds them. A broken lane mask must fail these checks.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "render_helpers.hpp"
#include "sortlast/render/camera.hpp"
#include "sortlast/render/raycast.hpp"
#include "sortlast/render/raycast_simd.hpp"
#include "sortlast/render/transfer_function.hpp"
#include "sortlast/volume/load.hpp"
#include "sortlast/volume/synthetic.hpp"

namespace sortlast {
namespace {

using test::max_difference;

constexpr double kTolerance = 1.0 / 255;

RenderOptions options_for(Renderer renderer, int threads = 1) {
  RenderOptions o;
  o.renderer = renderer;
  o.threads = threads;
  return o;
}

TransferFunction preset(const char* name) { return parse_transfer_function(transfer_function_text(name), name); }

// `volume` as one brick whose voxels are stored as T, rounded (the values of the float volume
// are what the renderer's table is built over, so they must be T's values already).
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

// A Marschner-Lobb field scaled onto [lo, hi] and rounded, so that T holds it exactly.
Volume quantised(const Dims3& dims, double lo, double hi) {
  Volume v = make_marschner_lobb(dims);
  v.spacing = {1.0, 1.2, 0.9};
  const float vmin = v.min_value, vmax = v.max_value;
  for (float& x : v.voxels) x = static_cast<float>(std::lround(lo + (hi - lo) * (x - vmin) / (vmax - vmin)));
  update_value_range(v);
  return v;
}

// The one-brick image of `v` stored as T with both renderers; their largest difference.
template <StoredVoxel T>
double scalar_against_simd(const Volume& v, const TransferFunction& tf, const Camera& cam, int threads = 1) {
  const KdTree tree = KdTree::build(v.dims, 1, v.spacing);
  const Brick brick = brick_as<T>(v, tree.brick(0));
  const Image<RGBA32> scalar = render_brick(brick, volume_info(v), tf, cam, options_for(Renderer::scalar));
  RenderStats stats;
  const Image<RGBA32> simd = render_brick(brick, volume_info(v), tf, cam, options_for(Renderer::simd, threads), &stats);
  EXPECT_GT(count_nonblank(scalar), cam.width * cam.height / 10);
  EXPECT_NE(std::string(stats.renderer), "scalar");
  EXPECT_GE(stats.lanes, stats.samples);
  return max_difference(scalar, simd);
}

const std::vector<ViewSpec>& views() {
  static const std::vector<ViewSpec> v = {{0, 0, 1, false}, {30, 20, 1.3, false}, {-135, -50, 1, true},
                                          {90, 0, 1.1, false}, {200, -35, 1.3, true}};
  return v;
}

// Runs `check` once on every instruction set the SIMD renderer can run on here.
template <class F>
void on_every_target(F check) {
  const std::vector<std::string> targets = simd_targets();
  ASSERT_FALSE(targets.empty());
  for (const std::string& target : targets) {
    SCOPED_TRACE("SIMD target " + target);
    force_simd_target_for_testing(target);
    check();
  }
  force_simd_target_for_testing("");
}

template <StoredVoxel T>
void every_view_within_tolerance(const Volume& v) {
  for (const char* name : {"mri", "cube", "ct-skin"}) {
    const TransferFunction tf = preset(name);
    for (const ViewSpec& view : views()) {
      const Camera cam = make_camera(view, VolumeFrame{v.dims, v.spacing}, 61, 53);
      EXPECT_LE(scalar_against_simd<T>(v, tf, cam), kTolerance) << name << ", azimuth " << view.azimuth;
    }
  }
}

TEST(SimdRenderer, EveryVoxelTypeOnEveryTargetMatchesTheScalarRenderer) {
  const Dims3 dims{37, 29, 26};
  on_every_target([&] {
    every_view_within_tolerance<float>(quantised(dims, 0, 1));
    every_view_within_tolerance<std::uint8_t>(quantised(dims, 0, 255));
    every_view_within_tolerance<std::int8_t>(quantised(dims, -128, 127));
    every_view_within_tolerance<std::uint16_t>(quantised(dims, 0, 60000));
    every_view_within_tolerance<std::int16_t>(quantised(dims, -1000, 3000));
  });
}

TEST(SimdRenderer, NonFiniteVoxelsAreTransparentAsInTheScalarRenderer) {
  Volume v = make_marschner_lobb({24, 22, 20});
  for (std::size_t i = 0; i < v.voxels.size(); i += 37) v.voxels[i] = std::numeric_limits<float>::quiet_NaN();
  update_value_range(v);
  const Camera cam = make_camera({25, 15, 1, false}, VolumeFrame{v.dims, v.spacing}, 40, 40);
  on_every_target([&] { EXPECT_LE(scalar_against_simd<float>(v, preset("mri"), cam), kTolerance); });
}

// P = 1 against P = 2..16 bricks, each brick rendered by the SIMD renderer with 1, 2 or 7
// threads, composited: within 1/255 of the scalar one-brick image, and the same image for
// every thread count.
TEST(SimdRenderer, BricksComposeToTheScalarOneBrickImage) {
  const Volume v = quantised({33, 29, 25}, 0, 255);
  for (const char* name : {"mri", "cube"}) {
    const TransferFunction tf = preset(name);
    for (const ViewSpec& view : {views()[1], views()[2]}) {
      const Camera cam = make_camera(view, VolumeFrame{v.dims, v.spacing}, 48, 40);
      const Image<RGBA32> oracle = render_volume(v, tf, cam, options_for(Renderer::scalar));
      for (int count = 1; count <= 16; ++count) {
        const Image<RGBA32> one_thread = test::render_in_bricks(v, count, tf, cam, false, options_for(Renderer::simd, 1));
        EXPECT_LE(max_difference(oracle, one_thread), kTolerance) << name << ", " << count << " bricks";
        for (int threads : {2, 7})
          EXPECT_EQ(max_difference(one_thread, test::render_in_bricks(v, count, tf, cam, false,
                                                                      options_for(Renderer::simd, threads))),
                    0.0)
              << name << ", " << count << " bricks, " << threads << " threads";
      }
    }
  }
}

TEST(SimdRenderer, SameImageBitForBitForAnyThreadCount) {
  const Volume v = quantised({40, 36, 30}, -1000, 3000);
  const KdTree tree = KdTree::build(v.dims, 1, v.spacing);
  const Brick brick = brick_as<std::int16_t>(v, tree.brick(0));
  for (const char* name : {"ct-skin", "cube"}) {
    const TransferFunction tf = preset(name);
    for (const ViewSpec& view : views()) {
      const Camera cam = make_camera(view, VolumeFrame{v.dims, v.spacing}, 97, 83);
      RenderStats one_stats;
      const Image<RGBA32> one = render_brick(brick, volume_info(v), tf, cam, options_for(Renderer::simd, 1), &one_stats);
      for (int threads : {2, 7}) {
        RenderStats stats;
        const Image<RGBA32> many = render_brick(brick, volume_info(v), tf, cam, options_for(Renderer::simd, threads), &stats);
        EXPECT_EQ(max_difference(one, many), 0.0) << name << ", " << threads << " threads";
        EXPECT_EQ(stats.samples, one_stats.samples);
        EXPECT_EQ(stats.lanes, one_stats.lanes);
      }
    }
  }
}

// Shaded integer bricks sample their voxel records (each voxel with its gradient, made once per
// brick): the same image bit for bit as gradients computed per sample, on every instruction set,
// for 8- and 16-bit voxels; the records are 8 bytes a voxel; none are made for floats, or for
// values that span too much for exact 16-bit gradients.
TEST(SimdRenderer, VoxelRecordsGiveTheSameImageAsGradientsPerSample) {
  const Volume v = quantised({41, 35, 29}, -1000, 3000);
  const Volume wide = quantised({41, 35, 29}, 0, 40000);
  const KdTree tree = KdTree::build(v.dims, 1, v.spacing);
  const Camera cam = make_camera(views()[1], VolumeFrame{v.dims, v.spacing}, 71, 67);
  RenderOptions off = options_for(Renderer::simd);
  off.voxel_records = false;
  const auto check = [&](const Brick& brick, const Volume& volume, const char* tf, bool made) {
    const BrickRenderer with(brick, volume_info(volume), preset(tf), options_for(Renderer::simd));
    const BrickRenderer without(brick, volume_info(volume), preset(tf), off);
    EXPECT_EQ(with.bytes() - without.bytes(), made ? 8 * brick.voxel_count() : 0) << tf;
    on_every_target([&] { EXPECT_EQ(max_difference(with.render(cam), without.render(cam)), 0.0) << tf; });
  };
  check(brick_as<std::int16_t>(v, tree.brick(0)), v, "ct-skin", true);
  check(brick_as<float>(v, tree.brick(0)), v, "ct-skin", false);
  check(brick_as<std::uint16_t>(wide, tree.brick(0)), wide, "ct-skin", false);
  const Volume bytes = quantised({41, 35, 29}, 0, 255);
  check(brick_as<std::uint8_t>(bytes, tree.brick(0)), bytes, "mri", true);
}

// The scalar renderer's contract for the counts: every owned lattice sample is taken, jumped
// over or left after termination. The SIMD renderer skips no sample the scalar one takes; it
// may take some the scalar one skips (the lanes of a packet in a block that is not transparent
// are all sampled), which the image does not see.
TEST(SimdRenderer, SampleCountsAddUp) {
  const Volume v = make_cube_frame({40, 36, 30}, 2);
  const Camera cam = make_camera({33, 21, 1, false}, VolumeFrame{v.dims, v.spacing}, 48, 48);
  RenderOptions off = options_for(Renderer::simd);
  off.skip_empty_space = false;
  RenderStats on_stats, off_stats, scalar_stats;
  render_volume(v, preset("cube"), cam, options_for(Renderer::simd), &on_stats);
  render_volume(v, preset("cube"), cam, off, &off_stats);
  render_volume(v, preset("cube"), cam, options_for(Renderer::scalar), &scalar_stats);
  EXPECT_EQ(on_stats.samples + on_stats.skipped_empty + on_stats.skipped_terminated,
            off_stats.samples + off_stats.skipped_terminated);
  EXPECT_EQ(on_stats.rays, scalar_stats.rays);
  EXPECT_LE(on_stats.skipped_empty, scalar_stats.skipped_empty);
  EXPECT_GE(on_stats.samples, scalar_stats.samples);
  EXPECT_GT(on_stats.skipped_empty, 0);
  // The occupied hull leaves out part of the empty space, and only the SIMD renderer with
  // skipping has one.
  EXPECT_GT(on_stats.skipped_hull, 0);
  EXPECT_LE(on_stats.skipped_hull, on_stats.skipped_empty);
  EXPECT_EQ(off_stats.skipped_hull, 0);
  EXPECT_EQ(scalar_stats.skipped_hull, 0);
  EXPECT_EQ(scalar_stats.lanes, 0);
  EXPECT_STREQ(scalar_stats.renderer, "scalar");
}

// The test hook that breaks the SIMD renderer's lane mask: the comparisons above must see it.
TEST(SimdRenderer, ABrokenLaneMaskIsCaught) {
  const Volume v = quantised({37, 29, 26}, 0, 255);
  const Camera cam = make_camera(views()[1], VolumeFrame{v.dims, v.spacing}, 61, 53);
  set_simd_fault_for_testing(true);
  const double broken = scalar_against_simd<std::uint8_t>(v, preset("mri"), cam);
  set_simd_fault_for_testing(false);
  EXPECT_GT(broken, kTolerance);
  EXPECT_LE(scalar_against_simd<std::uint8_t>(v, preset("mri"), cam), kTolerance);
}

TEST(SimdRenderer, RendererNames) {
  EXPECT_EQ(parse_renderer("scalar"), Renderer::scalar);
  EXPECT_EQ(parse_renderer("simd"), Renderer::simd);
  EXPECT_THROW(parse_renderer("avx"), std::invalid_argument);
  EXPECT_THROW(force_simd_target_for_testing("no such target"), std::invalid_argument);
}

// The real volumes, when present: their stored type is what the command keeps (int16 for the
// CT head, whose values are integers), views of the benchmark at a smaller size.
TEST(SimdRenderer, RealHeadsMatchTheScalarRenderer) {
  // $SORTLAST_DATA, else the source tree's data/ (where scripts/get-data puts the heads).
  const std::filesystem::path dir = resolve_data_dir("", source_data_dir());
  if (dir.empty() || !std::filesystem::exists(dir / "ct-head")) GTEST_SKIP() << "no ct-head in $SORTLAST_DATA or data/";
  struct Case {
    const char* volume;
    const char* transfer;
    ViewSpec view;
  };
  for (const Case& c : {Case{"ct-head", "ct-skin", {}}, Case{"ct-head", "ct-bone", {}},
                        Case{"ct-head", "ct-skin", {40, 10, 1, true}}, Case{"mri-head", "mri", {}}}) {
    SCOPED_TRACE(std::string(c.volume) + " " + c.transfer);
    const Volume v = load_volume(c.volume, dir);
    const Camera cam = make_camera(c.view, VolumeFrame{v.dims, v.spacing}, 256, 256);
    const bool integers = v.min_value >= -32768 && v.max_value <= 32767 &&
                          std::all_of(v.voxels.begin(), v.voxels.end(), [](float x) { return x == std::round(x); });
    const double d = integers ? scalar_against_simd<std::int16_t>(v, preset(c.transfer), cam, 2)
                              : scalar_against_simd<float>(v, preset(c.transfer), cam, 2);
    EXPECT_LE(d, kTolerance);
    std::printf("%s %s: largest difference from the scalar image %.3f / 255\n", c.volume, c.transfer, d * 255);
  }
}

}  // namespace
}  // namespace sortlast
