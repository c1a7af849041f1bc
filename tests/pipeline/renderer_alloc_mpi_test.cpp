// One Renderer serves many frames without allocating again: the second and later render() calls
// of one size allocate no pixel storage (counted by the image allocator) and, through operator
// new (counted by replacing it), fewer bytes than an eighth of one image, with each method that
// allocates nothing after its first frame (all but serial), gathered or kept distributed, with a
// background, and after the size changed and changed back.
#include <gtest/gtest.h>
#include <mpi.h>

#include <atomic>
#include <cstdlib>
#include <new>
#include <optional>
#include <string>
#include <vector>

#include "counting_new.hpp"
#include "mpi_world.hpp"
#include "sortlast/image/image.hpp"
#include "sortlast/render.hpp"
#include "sortlast/volume/synthetic.hpp"

namespace sortlast {
namespace {

namespace sl = sortlast::api;

using test::allocated_bytes;
using test::allocations;
using test::counting;
using test::world_rank;
using test::world_size;

constexpr std::int64_t kWidth = 96, kHeight = 80;
constexpr long long kImageBytes = kWidth * kHeight * 16;

// What one call allocated on this rank.
struct Allocated {
  long long pixel_bytes = 0;  // pixel storage (images, buffers of pixels)
  long calls = 0;             // operator new
  long long bytes = 0;        // through operator new
};

template <class F>
Allocated allocated_by(F&& call) {
  allocations = 0;
  allocated_bytes = 0;
  const std::int64_t pixels_before = pixel_bytes_allocated().load();
  counting = true;
  call();
  counting = false;
  return {pixel_bytes_allocated().load() - pixels_before, allocations.load(), allocated_bytes.load()};
}

// A renderer over this rank's slab (along z) of a sphere that every slab shows part of.
struct SlabRenderer {
  Volume v = make_sphere({40, 36, 32});
  sl::Box box;
  std::vector<float> voxels;
  std::optional<sl::Renderer> renderer;

  explicit SlabRenderer(const std::string& method) {
    const std::int64_t nz = v.dims[2];
    box.lo = {0, 0, nz * world_rank() / world_size()};
    box.hi = {v.dims[0], v.dims[1], nz * (world_rank() + 1) / world_size()};
    for (std::int64_t z = box.lo[2]; z < box.hi[2]; ++z)
      for (std::int64_t y = 0; y < v.dims[1]; ++y)
        for (std::int64_t x = 0; x < v.dims[0]; ++x) voxels.push_back(v.at(x, y, z));
    sl::BrickSource src;
    src.voxels = voxels.data();
    src.type = sl::VoxelType::float32;
    src.box = box;
    src.global_dims = v.dims;
    sl::RenderSettings s;
    s.width = kWidth;
    s.height = kHeight;
    s.transfer = "cube";
    s.method = method;
    s.threads = 1;
    renderer.emplace(MPI_COMM_WORLD, src, s);
  }
};

// Every rank's largest of `value`.
long long largest(long long value) {
  MPI_Allreduce(MPI_IN_PLACE, &value, 1, MPI_LONG_LONG, MPI_MAX, MPI_COMM_WORLD);
  return value;
}

void expect_no_image_allocated(const Allocated& a, const std::string& what) {
  EXPECT_EQ(largest(a.pixel_bytes), 0) << what << ": pixel storage allocated (rank " << world_rank() << ": "
                                       << a.pixel_bytes << " bytes)";
  EXPECT_LT(largest(a.bytes), kImageBytes / 8)
      << what << ": rank " << world_rank() << " allocated " << a.bytes << " bytes in " << a.calls << " calls";
}

const sl::View kView{30, 20, 1, false};
const sl::View kOther{140, -25, 1.2, false};

TEST(RendererAllocation, TheSecondFrameOfOneSizeAllocatesNoImage) {
  for (const std::string method : {"bsbrc", "bs", "bsbr", "bslc", "radixk", "direct", "bsi-rle"}) {
    SlabRenderer r(method);
    const Allocated first = allocated_by([&] { (void)r.renderer->render(kView); });
    // The first frame does allocate its images (which is what the counter must see).
    EXPECT_GT(largest(first.pixel_bytes), kImageBytes / 2) << method;
    expect_no_image_allocated(allocated_by([&] { (void)r.renderer->render(kView); }), method + ", second frame");
    // Another view (another order, so another plan) still allocates no pixel storage.
    const Allocated other = allocated_by([&] { (void)r.renderer->render(kOther); });
    EXPECT_EQ(largest(other.pixel_bytes), 0) << method << ", another view";
    expect_no_image_allocated(allocated_by([&] { (void)r.renderer->render(kOther); }), method + ", that view again");
    // Kept distributed: the first such frame may size the compositor's buffers, not the next.
    (void)r.renderer->render(kView, {0, true});
    expect_no_image_allocated(allocated_by([&] { (void)r.renderer->render(kView, {0, true}); }),
                              method + ", kept distributed");
  }
}

TEST(RendererAllocation, NoImageAfterTheFirstFrameOfEachSizeOrBackground) {
  SlabRenderer r("bsbrc");
  (void)r.renderer->render(kView);
  // The same size again: no allocation at all in the setter.
  const Allocated same = allocated_by([&] { r.renderer->set_size(kWidth, kHeight); });
  EXPECT_EQ(largest(same.pixel_bytes), 0);
  expect_no_image_allocated(allocated_by([&] { (void)r.renderer->render(kView); }), "after set_size to the same");
  // Another size and back: the first frame of each allocates, the second does not.
  r.renderer->set_size(kWidth / 2, kHeight / 2);
  (void)r.renderer->render(kView);
  const Allocated half = allocated_by([&] { (void)r.renderer->render(kView); });
  EXPECT_EQ(largest(half.pixel_bytes), 0) << "half size, second frame";
  r.renderer->set_size(kWidth, kHeight);
  (void)r.renderer->render(kView);
  expect_no_image_allocated(allocated_by([&] { (void)r.renderer->render(kView); }), "full size again");
  // Previews and full frames taking turns (as `sortlast view` does): each size's compositor and
  // buffer are kept, so neither the setter nor the frame allocates pixels, even the first time back.
  for (int turn = 0; turn < 2; ++turn) {
    for (const std::int64_t side : {kWidth / 2, kWidth}) {
      const Allocated set = allocated_by([&] { r.renderer->set_size(side, side * kHeight / kWidth); });
      EXPECT_EQ(largest(set.pixel_bytes), 0) << "set_size to " << side << ", turn " << turn;
      expect_no_image_allocated(allocated_by([&] { (void)r.renderer->render(kView); }),
                                "the first frame back at width " + std::to_string(side) + ", turn " +
                                    std::to_string(turn));
    }
  }
  // A background: its buffer is made once.
  sl::Options o;
  o.background = {0.1, 0.1, 0.1, 1};
  r.renderer->set_options(o);
  (void)r.renderer->render(kView);
  expect_no_image_allocated(allocated_by([&] { (void)r.renderer->render(kView); }), "with a background");
}

}  // namespace
}  // namespace sortlast
