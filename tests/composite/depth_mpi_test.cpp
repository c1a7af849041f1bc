// Depth compositing on every process count this program is run with: every method name (both
// remainder strategies for bs and bsi) gives exactly the nearest-wins reference, ties to the lower
// rank (or to the rank earlier in a given order), and so does the simulator; mismatched operators
// and narrow wire formats are refused alike on every rank.
#include <gtest/gtest.h>
#include <mpi.h>

#include <algorithm>
#include <numeric>

#include "depth_images.hpp"
#include "sortlast/comm/mpi_communicator.hpp"
#include "sortlast/composite/compositor.hpp"
#include "sortlast/composite/simulator.hpp"

namespace sortlast {
namespace {

using sortlast::testing::depth_reference;
using sortlast::testing::random_depth_image;

// Every method name, serial included, with both remainder strategies where they apply.
std::vector<CompositeOptions> every_method(const std::vector<int>& order) {
  std::vector<CompositeOptions> out;
  for (const std::string& name : all_method_names()) {
    const Method m = parse_method(name);
    CompositeOptions o{m, order, Remainder::telescope};
    o.op = Operator::depth;
    out.push_back(o);
    if (traits(m.schedule).rounds == binary_rounds) {
      o.remainder = Remainder::fold;
      if (!m.serial) out.push_back(o);
    }
  }
  return out;
}

std::string describe(const CompositeOptions& o) {
  return method_name(o.method) + "/" + std::string(remainder_name(o.remainder));
}

// Rank r's subimage; every third rank is blank when `blank_ranks` is set.
Image<RGBAZ32> subimage(int rank, std::int64_t w, std::int64_t h, bool blank_ranks) {
  if (blank_ranks && rank % 3 == 1) return Image<RGBAZ32>(w, h);
  return random_depth_image(w, h, 500u + static_cast<std::uint32_t>(rank));
}

std::vector<Image<RGBAZ32>> all_subimages(int ranks, std::int64_t w, std::int64_t h, bool blank_ranks) {
  std::vector<Image<RGBAZ32>> out;
  for (int r = 0; r < ranks; ++r) out.push_back(subimage(r, w, h, blank_ranks));
  return out;
}

std::vector<int> identity(int p) {
  std::vector<int> order(static_cast<std::size_t>(p));
  std::iota(order.begin(), order.end(), 0);
  return order;
}

// The number of pixels at which `a` and `b` differ in any bit.
std::int64_t differing_pixels(const Image<RGBAZ32>& a, const Image<RGBAZ32>& b) {
  std::int64_t n = 0;
  for (std::int64_t i = 0; i < a.pixel_count(); ++i) n += !(a.data()[i] == b.data()[i]);
  return n;
}

void check_every_method(std::int64_t w, std::int64_t h, bool blank_ranks, const std::vector<int>& order) {
  auto comm = make_world_communicator();
  const int p = comm->size();
  const Image<RGBAZ32> want = depth_reference(all_subimages(p, w, h, blank_ranks), order.empty() ? identity(p) : order);
  for (const CompositeOptions& options : every_method(order)) {
    const auto result = composite(*comm, subimage(comm->rank(), w, h, blank_ranks), options);
    if (comm->rank() != 0) {
      EXPECT_EQ(result.image.pixel_count(), 0);
      continue;
    }
    ASSERT_EQ(result.image.width(), w);
    ASSERT_EQ(result.image.height(), h);
    EXPECT_EQ(differing_pixels(result.image, want), 0) << describe(options);
  }
}

TEST(DepthComposite, EveryMethodMatchesTheReferenceInRankOrder) { check_every_method(61, 43, false, {}); }

TEST(DepthComposite, BlankRanksAndOddSize) { check_every_method(77, 31, true, {}); }

// With an order, ties go to the rank earlier in it (here the reverse of rank order).
TEST(DepthComposite, AGivenOrderBreaksTies) {
  int p = 0;
  MPI_Comm_size(MPI_COMM_WORLD, &p);
  std::vector<int> reverse = identity(p);
  std::reverse(reverse.begin(), reverse.end());
  check_every_method(40, 40, false, reverse);
}

// The reference itself has ties to break: at some pixel two ranks' fragments share the nearest
// depth, and the lower rank's is the one kept.
TEST(DepthComposite, TiesOccurAndGoToTheLowerRank) {
  auto comm = make_world_communicator();
  if (comm->size() < 2) GTEST_SKIP() << "needs two ranks";
  const auto images = all_subimages(comm->size(), 61, 43, false);
  const Image<RGBAZ32> want = depth_reference(images, identity(comm->size()));
  std::int64_t ties = 0;
  for (std::int64_t i = 0; i < want.pixel_count(); ++i) {
    const RGBAZ32& a = images[0].data()[i];
    const RGBAZ32& b = images[1].data()[i];
    if (!is_blank(a) && !is_blank(b) && a.depth() == b.depth() && !(a == b) && want.data()[i] == a) ++ties;
  }
  EXPECT_GT(ties, 10);
  CompositeOptions options{parse_method("bsbrc"), {}, Remainder::telescope};
  options.op = Operator::depth;
  const auto result = composite(*comm, Image<RGBAZ32>(images[static_cast<std::size_t>(comm->rank())]), options);
  if (comm->rank() == 0) {
    EXPECT_EQ(differing_pixels(result.image, want), 0);
  }
}

TEST(DepthComposite, SimulatorMatchesTheMpiRun) {
  auto comm = make_world_communicator();
  const int p = comm->size();
  for (const CompositeOptions& options : every_method({})) {
    const auto result = composite(*comm, subimage(comm->rank(), 50, 34, true), options);
    if (comm->rank() != 0) continue;
    const SimulationResult<RGBAZ32> sim = simulate(all_subimages(p, 50, 34, true), options);
    EXPECT_EQ(differing_pixels(sim.image, result.image), 0) << describe(options);
    ASSERT_EQ(sim.all.size(), result.all.size());
    for (int r = 0; r < p; ++r)
      EXPECT_EQ(sim.all[r].bytes_received(), result.all[r].bytes_received()) << describe(options) << " rank " << r;
  }
}

// A compositor called frame after frame on the caller's pixels (copied in, their blank ones
// brought to one form) equals the simulator to the bit.
TEST(DepthComposite, ReusedCompositorOnTheCallersPixelsMatchesTheSimulator) {
  auto comm = make_world_communicator();
  const int p = comm->size();
  for (const CompositeOptions& options : every_method({})) {
    Compositor<RGBAZ32> compositor(*comm, 50, 34, options);
    for (const bool blank_ranks : {true, false, true}) {
      const auto images = all_subimages(p, 50, 34, blank_ranks);
      const Image<RGBAZ32>& mine = images[static_cast<std::size_t>(comm->rank())];
      const auto& frame = compositor.composite(std::span<const RGBAZ32>(mine.data(), mine.pixels().size()));
      if (comm->rank() != 0) continue;
      Image<RGBAZ32> got(50, 34);
      std::copy(frame.image.begin(), frame.image.end(), got.data());
      EXPECT_EQ(differing_pixels(simulate(images, options).image, got), 0) << describe(options);
    }
  }
}

// A depth pixel travels as its 20 bytes: binary swap with full pixels on P = 2^k ranks receives
// (1 - 1/P) of the image per rank.
TEST(DepthComposite, FullPixelsCostTwentyBytesEach) {
  auto comm = make_world_communicator();
  const int p = comm->size();
  if (p & (p - 1)) GTEST_SKIP() << "needs a power of two";
  CompositeOptions options{parse_method("bs"), {}, Remainder::telescope};
  options.op = Operator::depth;
  const auto result = composite(*comm, subimage(comm->rank(), 64, 32, false), options);
  if (comm->rank() == 0) {
    EXPECT_EQ(result.summary.m_max, 20 * 64 * 32 - 20 * 64 * 32 / p);
  }
}

TEST(DepthComposite, MismatchesAreRefusedOnEveryRank) {
  auto comm = make_world_communicator();
  CompositeOptions depth{parse_method("bsbrc"), {}, Remainder::telescope};
  depth.op = Operator::depth;
  EXPECT_THROW(composite(*comm, Image<RGBA32>(8, 8), depth), std::invalid_argument);
  CompositeOptions over{parse_method("bsbrc"), {}, Remainder::telescope};
  EXPECT_THROW(composite(*comm, Image<RGBAZ32>(8, 8), over), std::invalid_argument);
  over.method = parse_method("serial");
  EXPECT_THROW(composite(*comm, Image<RGBAZ32>(8, 8), over), std::invalid_argument);
  EXPECT_THROW(Compositor<RGBAZ32>(*comm, 8, 8, over), std::invalid_argument);
  CompositeOptions serial_depth = depth;
  serial_depth.method = parse_method("serial");
  EXPECT_THROW(Compositor<RGBA32>(*comm, 8, 8, serial_depth), std::invalid_argument);
  depth.wire = WireFormat::half;
  EXPECT_THROW(composite(*comm, Image<RGBAZ32>(8, 8), depth), std::invalid_argument);
  EXPECT_THROW(plans_for(depth, comm->size(), 8, 8, PixelFormat::rgbaz32), std::invalid_argument);
  EXPECT_THROW(simulate(std::vector<Image<RGBAZ32>>(2, Image<RGBAZ32>(8, 8)), over), std::invalid_argument);
}

}  // namespace
}  // namespace sortlast
