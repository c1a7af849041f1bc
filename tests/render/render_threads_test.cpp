// Threads inside a rank and the renderer's bookkeeping: the image does not depend on the thread
// count (bit for bit), bricks rendered with threads still compose to the one-brick image, a
// BrickRenderer reused across views equals render_brick, bad thread counts are refused, the
// sample counts add up in one table of counters, and the brick takes about 4 bytes a voxel.
#include <gtest/gtest.h>

#include <cstdlib>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>

#include "render_helpers.hpp"
#include "sortlast/render/camera.hpp"
#include "sortlast/render/raycast.hpp"
#include "sortlast/render/threads.hpp"
#include "sortlast/render/transfer_function.hpp"
#include "sortlast/volume/synthetic.hpp"

namespace sortlast {
namespace {

using test::max_difference;

Volume test_volume() {
  Volume v = make_marschner_lobb({33, 29, 25});
  v.spacing = {1.0, 1.2, 0.9};
  return v;
}

const std::vector<ViewSpec>& views() {
  static const std::vector<ViewSpec> v = {{0, 0, 1, false}, {30, 20, 1.3, false}, {-135, -50, 1, true}};
  return v;
}

RenderOptions with_threads(int threads) {
  RenderOptions o;
  o.threads = threads;
  return o;
}

TEST(Threads, SameImageBitForBitForAnyThreadCount) {
  const Volume v = test_volume();
  const TransferFunction tf = parse_transfer_function(transfer_function_text("cube"), "cube");
  const KdTree tree = KdTree::build(v.dims, 1, v.spacing);
  const Brick brick = extract_brick(v, tree.brick(0));
  for (const ViewSpec& view : views()) {
    // 97 x 83: tiles of 32 that do not divide the image.
    const Camera cam = make_camera(view, VolumeFrame{v.dims, v.spacing}, 97, 83);
    RenderStats one_stats;
    const Image<RGBA32> one = render_brick(brick, volume_info(v), tf, cam, with_threads(1), &one_stats);
    ASSERT_GT(count_nonblank(one), 1000);
    EXPECT_EQ(one_stats.threads, 1);
    for (int threads : {2, 3, 7}) {
      RenderStats stats;
      const Image<RGBA32> many = render_brick(brick, volume_info(v), tf, cam, with_threads(threads), &stats);
      EXPECT_EQ(max_difference(one, many), 0.0) << threads << " threads, azimuth " << view.azimuth;
      EXPECT_EQ(stats.threads, threads);
      EXPECT_EQ(stats.rays, one_stats.rays);
      EXPECT_EQ(stats.samples, one_stats.samples);
      EXPECT_EQ(stats.shaded, one_stats.shaded);
      EXPECT_EQ(stats.skipped_empty, one_stats.skipped_empty);
      EXPECT_EQ(stats.skipped_terminated, one_stats.skipped_terminated);
    }
  }
}

TEST(Threads, BricksRenderedWithTwoThreadsComposeToTheOneBrickImage) {
  const Volume v = test_volume();
  const TransferFunction tf = parse_transfer_function(transfer_function_text("cube"), "cube");
  for (const ViewSpec& view : views()) {
    const Camera cam = make_camera(view, VolumeFrame{v.dims, v.spacing}, 48, 40);
    const Image<RGBA32> one = render_volume(v, tf, cam, with_threads(1));
    for (int count : {2, 5, 8}) {
      const Image<RGBA32> many = test::render_in_bricks(v, count, tf, cam, false, with_threads(2));
      EXPECT_LE(max_difference(one, many), 1.0 / 255) << count << " bricks, azimuth " << view.azimuth;
      EXPECT_EQ(max_difference(test::render_in_bricks(v, count, tf, cam, false, with_threads(1)), many), 0.0);
    }
  }
}

TEST(BrickRenderer, ReusedAcrossViewsEqualsRenderBrick) {
  const Volume v = test_volume();
  const TransferFunction tf = parse_transfer_function(transfer_function_text("cube"), "cube");
  const KdTree tree = KdTree::build(v.dims, 4, v.spacing);
  const Brick brick = extract_brick(v, tree.brick(2));
  const BrickRenderer renderer(brick, volume_info(v), tf, with_threads(2));
  for (const ViewSpec& view : views()) {
    const Camera cam = make_camera(view, VolumeFrame{v.dims, v.spacing}, 40, 40);
    EXPECT_EQ(max_difference(renderer.render(cam), render_brick(brick, volume_info(v), tf, cam)), 0.0);
  }
}

TEST(RenderOptions, BadThreadCountsAreRefused) {
  const Volume v = test_volume();
  const TransferFunction tf = parse_transfer_function(transfer_function_text("cube"), "cube");
  const Camera cam = make_camera({}, VolumeFrame{v.dims, v.spacing}, 8, 8);
  for (int threads : {0, -1, kMaxRenderThreads + 1}) {
    try {
      render_volume(v, tf, cam, with_threads(threads));
      ADD_FAILURE() << threads << " threads accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(std::string(e.what()), "render threads must be in 1..1024, not " + std::to_string(threads));
    }
  }
}

// Every owned lattice sample is taken, jumped over in empty space, or left after early
// termination: the three counts add up to the same total with skipping on and off.
TEST(RenderStats, SampleCountsAddUp) {
  const Volume v = make_cube_frame({40, 36, 30}, 2);
  const TransferFunction tf = parse_transfer_function(transfer_function_text("cube"), "cube");
  RenderOptions off;
  off.skip_empty_space = false;
  const Camera cam = make_camera({33, 21, 1, false}, VolumeFrame{v.dims, v.spacing}, 48, 48);
  RenderStats on_stats, off_stats;
  render_volume(v, tf, cam, {}, &on_stats);
  render_volume(v, tf, cam, off, &off_stats);
  EXPECT_GT(on_stats.skipped_empty, on_stats.samples);  // a thin frame: mostly empty space
  EXPECT_EQ(off_stats.skipped_empty, 0);
  EXPECT_GT(on_stats.shaded, 0);
  EXPECT_EQ(on_stats.shaded, off_stats.shaded);
  EXPECT_EQ(on_stats.samples + on_stats.skipped_empty + on_stats.skipped_terminated,
            off_stats.samples + off_stats.skipped_terminated);
  EXPECT_GT(on_stats.samples_per_second(), 0.0);
}

// The ray counters are one list: kRayCounters names every field of RayCounts once, += adds each
// of them, and RenderStats carries them under the same names.
TEST(RenderStats, RayCountersAreOneTable) {
  RayCounts a, b;
  std::int64_t value = 1;
  std::set<std::string> names;
  for (const RayCounter& counter : kRayCounters) {
    b.*counter.field = value++;
    EXPECT_TRUE(names.insert(counter.name).second) << counter.name;
  }
  a += b;
  a += b;
  value = 1;
  for (const RayCounter& counter : kRayCounters) EXPECT_EQ(a.*counter.field, 2 * value++) << counter.name;
  RenderStats stats;
  static_cast<RayCounts&>(stats) = a;
  EXPECT_EQ(stats.rays, 2);
  EXPECT_EQ(stats.lanes, a.lanes);
  EXPECT_EQ(names.count("skipped_hull"), 1u);
}

// float32 voxels, one byte per 4^3 block and 16 bytes per box of the occupied hull: 4 + 1/64
// bytes a voxel for a large brick, and the hull's boxes (runs of blocks along x) under 0.01 more
// for this sphere.
TEST(RenderStats, BrickBytesPerVoxel) {
  const Volume v = make_sphere({64, 64, 64});
  const TransferFunction tf = parse_transfer_function(transfer_function_text("cube"), "cube");
  const KdTree tree = KdTree::build(v.dims, 1, v.spacing);
  const Brick brick = extract_brick(v, tree.brick(0));
  const BrickRenderer renderer(brick, volume_info(v), tf);
  const std::int64_t blocks = 16 * 16 * 16;  // the owned box [0, 63)^3 in blocks of 4
  EXPECT_GT(renderer.hull_boxes(), 0);
  EXPECT_EQ(renderer.bytes(), brick.voxel_count() * 4 + blocks + 16 * renderer.hull_boxes());
  RenderStats stats;
  renderer.render(make_camera({}, VolumeFrame{v.dims, v.spacing}, 16, 16), &stats);
  EXPECT_EQ(stats.brick_bytes, renderer.bytes());
  EXPECT_LE(static_cast<double>(stats.brick_bytes) / static_cast<double>(brick.voxel_count()), 4.026);
}

// Sets an environment variable for one scope, restoring what was there.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const char* value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old;
    if (value) setenv(name, value, 1);
    else unsetenv(name);
  }
  ~ScopedEnv() {
    if (old_) setenv(name_, old_->c_str(), 1);
    else unsetenv(name_);
  }

 private:
  const char* name_;
  std::optional<std::string> old_;
};

TEST(DefaultThreads, TheCoresAreSharedAmongTheRanksOfANode) {
  {
    const ScopedEnv ompi("OMPI_COMM_WORLD_LOCAL_SIZE", "3");
    EXPECT_EQ(ranks_on_this_node(), 3);
  }
  {
    const ScopedEnv ompi("OMPI_COMM_WORLD_LOCAL_SIZE", nullptr), mpich("MPI_LOCALNRANKS", "2");
    EXPECT_EQ(ranks_on_this_node(), 2);
  }
  {
    const ScopedEnv ompi("OMPI_COMM_WORLD_LOCAL_SIZE", "two"), mpich("MPI_LOCALNRANKS", nullptr);
    EXPECT_EQ(ranks_on_this_node(), 1);
  }
  const int cores = available_cores();
  EXPECT_GE(cores, 1);
  EXPECT_LE(default_render_threads(1), cores);
  EXPECT_GE(default_render_threads(1), 1);
  EXPECT_EQ(default_render_threads(1000000), 1);
}

}  // namespace
}  // namespace sortlast
