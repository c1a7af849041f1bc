// The whole pipeline over MPI: rank 0 holds the volume, bricks are distributed, every rank
// renders its brick, the subimages are composited in visibility order with every method, and
// the final image equals the single-process render within 1/255, with 1 and 2 threads per rank.
#include <gtest/gtest.h>

#include "render_helpers.hpp"
#include "sortlast/comm/mpi_communicator.hpp"
#include "sortlast/composite/compositor.hpp"
#include "sortlast/partition/brick.hpp"
#include "sortlast/render/camera.hpp"
#include "sortlast/render/pixel_convert.hpp"
#include "sortlast/render/raycast.hpp"
#include "sortlast/render/transfer_function.hpp"
#include "sortlast/volume/load.hpp"
#include "sortlast/volume/synthetic.hpp"

namespace sortlast {
namespace {

Communicator& world() {
  static std::unique_ptr<Communicator> comm = make_world_communicator();
  return *comm;
}

Volume test_volume() {
  Volume v = make_marschner_lobb({33, 31, 29});
  v.spacing = {1.0, 1.1, 1.3};
  return v;
}

TEST(Pipeline, DistributedBricksMatchTheVolume) {
  Communicator& comm = world();
  const Volume v = test_volume();  // every rank can make it, to check what it receives
  const Partition part = distribute_volume(comm, comm.rank() == 0 ? &v : nullptr);
  EXPECT_EQ(part.info.dims, v.dims);
  EXPECT_EQ(part.info.spacing, v.spacing);
  EXPECT_EQ(part.info.max_value, v.max_value);
  EXPECT_EQ(part.tree.brick_count(), comm.size());
  const Brick expected = extract_brick(v, part.tree.brick(comm.rank()));
  EXPECT_EQ(part.brick.owned, expected.owned);
  EXPECT_EQ(part.brick.origin, expected.origin);
  EXPECT_EQ(part.brick.voxels.to_floats(), expected.voxels.to_floats());
}

template <class P>
void check_every_method(const TransferFunction& tf, const ViewSpec& view, double tolerance, int threads = 1) {
  Communicator& comm = world();
  const Volume v = test_volume();
  const Partition part = distribute_volume(comm, comm.rank() == 0 ? &v : nullptr);
  const VolumeFrame frame{part.info.dims, part.info.spacing};
  const Camera camera = make_camera(view, frame, 64, 56);
  const std::vector<int> order = visibility_order(part.tree, camera, frame);
  RenderOptions options;
  options.threads = threads;
  const Image<RGBA32> mine = render_brick(part.brick, part.info, tf, camera, options);
  Image<P> reference;
  if (comm.rank() == 0) reference = convert_image<P>(render_volume(v, tf, camera));
  for (const char* name : {"bs", "bsbr", "bslc", "bsbrc", "serial"}) {
    const Method method = parse_method(name);
    const CompositeResult<P> result = composite(comm, convert_image<P>(mine), CompositeOptions{method, order});
    if (comm.rank() == 0) {
      ASSERT_EQ(result.image.width(), 64);
      EXPECT_GT(count_nonblank(result.image), 500);
      EXPECT_LE(test::max_difference(result.image, reference), tolerance)
          << name << " on " << comm.size() << " ranks, azimuth " << view.azimuth << ", " << threads << " threads";
    }
  }
}

TEST(Pipeline, EveryMethodEqualsTheSingleProcessImage) {
  const TransferFunction tf = parse_transfer_function(transfer_function_text("cube"), "cube");
  for (int threads : {1, 2})
    for (const ViewSpec& view : {ViewSpec{0, 0, 1, false}, ViewSpec{35, 25, 1.2, false}, ViewSpec{-120, -40, 1, true}})
      check_every_method<RGBA32>(tf, view, 1.0 / 255, threads);
}

TEST(Pipeline, OtherPixelFormats) {
  const TransferFunction tf = parse_transfer_function(transfer_function_text("cube"), "cube");
  check_every_method<GA64>(tf, ViewSpec{20, 10, 1, false}, 1.0 / 255);
  check_every_method<GA32>(tf, ViewSpec{20, 10, 1, false}, 1.0 / 255);
  // 8-bit channels round at every stage: allow a few steps.
  check_every_method<RGBA8>(tf, ViewSpec{20, 10, 1, false}, 3.0);
}

// A failure on rank 0 alone (reading the volume) is seen by every rank, without a hang.
TEST(Pipeline, RootReadFailureReachesEveryRank) {
  Communicator& comm = world();
  std::string error;
  if (comm.rank() == 0) {
    try {
      load_volume("/nonexistent/volume.nrrd", "/nonexistent");
    } catch (const std::exception& e) {
      error = e.what();
    }
    EXPECT_NE(error.find("no such file"), std::string::npos);
  }
  EXPECT_TRUE(any_rank_failed(comm, error));
  EXPECT_FALSE(any_rank_failed(comm, ""));
}

}  // namespace
}  // namespace sortlast
