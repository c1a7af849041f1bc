// Every method against the serial reference, on every process count this program is run with.
#include <gtest/gtest.h>
#include <mpi.h>

#include <numeric>

#include "sortlast/comm/mpi_communicator.hpp"
#include "sortlast/composite/compositor.hpp"
#include "sortlast/composite/simulator.hpp"
#include "test_images.hpp"

namespace sortlast {
namespace {

using sortlast::testing::max_difference;
using sortlast::testing::random_sparse_image;

// Every method but the reference, each binary one with both remainder strategies.
std::vector<CompositeOptions> all_methods(const std::vector<int>& order) {
  std::vector<CompositeOptions> out;
  for (const std::string& name : all_method_names()) {
    const Method m = parse_method(name);
    if (m.serial) continue;
    out.push_back({m, order, Remainder::telescope});
    if (traits(m.schedule).rounds == binary_rounds) out.push_back({m, order, Remainder::fold});
  }
  return out;
}

std::string describe(const CompositeOptions& o) {
  return method_name(o.method) + "/" + std::string(remainder_name(o.remainder)) + "/" +
         std::string(wire_format_name(o.wire));
}

int world_size() {
  int p = 0;
  MPI_Comm_size(MPI_COMM_WORLD, &p);
  return p;
}

template <class P>
double tolerance() {
  if constexpr (std::is_same_v<typename P::channel_type, double>) return 1e-12;
  else if constexpr (std::is_same_v<typename P::channel_type, float>) return 1e-5;
  else return 1.0 + std::log2(16.0);  // 8-bit rounding may differ by one level per "over" association
}

// A visibility order that is neither identity nor its reverse.
std::vector<int> shuffled_order(int p) {
  std::vector<int> order(static_cast<std::size_t>(p));
  std::iota(order.begin(), order.end(), 0);
  std::mt19937 rng(1234);
  std::shuffle(order.begin(), order.end(), rng);
  return order;
}

// Subimage of `rank`; when `blank_ranks` is set, every third rank renders nothing.
template <class P>
Image<P> subimage(int rank, std::int64_t w, std::int64_t h, bool blank_ranks) {
  if (blank_ranks && rank % 3 == 1) return Image<P>(w, h);
  return random_sparse_image<P>(w, h, 100u + static_cast<std::uint32_t>(rank));
}

// Composites all P subimages front to back in one process, from scratch.
template <class P>
Image<P> local_reference(const std::vector<int>& order, std::int64_t w, std::int64_t h, bool blank_ranks) {
  Image<P> acc(w, h);
  for (int r : order) {
    const Image<P> img = subimage<P>(r, w, h, blank_ranks);
    for (std::size_t i = 0; i < acc.pixels().size(); ++i) acc.pixels()[i] = over(acc.pixels()[i], img.pixels()[i]);
  }
  return acc;
}

template <class P>
class CompositeAgainstSerial : public ::testing::Test {
 protected:
  void check(std::int64_t w, std::int64_t h, bool blank_ranks, std::vector<int> order) {
    auto comm = make_world_communicator();
    const auto reference =
        composite(*comm, subimage<P>(comm->rank(), w, h, blank_ranks), {parse_method("serial"), order});
    if (comm->rank() == 0) {
      EXPECT_LE(max_difference(reference.image, local_reference<P>(order, w, h, blank_ranks)), tolerance<P>());
    }
    for (const CompositeOptions& options : all_methods(order)) {
      const auto result = composite(*comm, subimage<P>(comm->rank(), w, h, blank_ranks), options);
      if (comm->rank() != 0) {
        EXPECT_EQ(result.image.pixel_count(), 0);
        continue;
      }
      ASSERT_EQ(result.image.width(), w);
      ASSERT_EQ(result.image.height(), h);
      EXPECT_LE(max_difference(result.image, reference.image), tolerance<P>()) << describe(options);
      EXPECT_EQ(static_cast<int>(result.all.size()), comm->size());
    }
  }
};

using Formats = ::testing::Types<GA64, RGBA32, GA32, RGBA8>;
TYPED_TEST_SUITE(CompositeAgainstSerial, Formats);

TYPED_TEST(CompositeAgainstSerial, RandomSparseImagesInShuffledOrder) { this->check(64, 48, false, shuffled_order(world_size())); }

TYPED_TEST(CompositeAgainstSerial, OddSizeWithBlankRanks) { this->check(77, 31, true, shuffled_order(world_size())); }

TYPED_TEST(CompositeAgainstSerial, DefaultOrder) {
  std::vector<int> identity(static_cast<std::size_t>(world_size()));
  std::iota(identity.begin(), identity.end(), 0);
  this->check(40, 40, false, identity);
}

// Sides above 65535 (1 x 70000 and 70000 x 1) through every method: the rectangle encodings
// widen their header fields instead of refusing the image. Run at P <= 4 to stay fast.
class LargeSides : public CompositeAgainstSerial<RGBA8> {};

TEST_F(LargeSides, EveryMethodMatchesSerial) {
  if (world_size() > 4) GTEST_SKIP() << "run at P <= 4 only";
  check(70000, 1, true, shuffled_order(world_size()));
  check(1, 70000, false, shuffled_order(world_size()));
}

// The simulator does the same pixel work as the MPI run: the same image to the bit and the same
// bytes received by every rank.
TEST(Simulator, MatchesTheMpiRunExactly) {
  auto comm = make_world_communicator();
  const int p = comm->size();
  const std::vector<int> order = shuffled_order(p);
  std::vector<CompositeOptions> cases = all_methods(order);
  cases.push_back({parse_method("radixk-brc"), order, Remainder::telescope, {}, WireFormat::half});
  cases.push_back({parse_method("bsbrc"), order, Remainder::fold, {}, WireFormat::rgba8});
  cases.push_back({parse_method("serial"), order});
  if (p % 2 == 0) cases.push_back({parse_method("radixk-auto"), order, Remainder::telescope, {p / 2, 2}});
  for (const CompositeOptions& options : cases) {
    const auto mpi = composite(*comm, subimage<RGBA32>(comm->rank(), 61, 40, true), options);
    if (comm->rank() != 0) continue;
    std::vector<Image<RGBA32>> subimages;
    for (int r = 0; r < p; ++r) subimages.push_back(subimage<RGBA32>(r, 61, 40, true));
    const auto sim = simulate(std::move(subimages), options);
    EXPECT_EQ(max_difference(sim.image, mpi.image), 0.0) << describe(options);
    EXPECT_EQ(sim.summary.m_max, mpi.summary.m_max) << describe(options);
    EXPECT_EQ(sim.summary.bytes_sent, mpi.summary.bytes_sent) << describe(options);
    ASSERT_EQ(sim.all.size(), mpi.all.size());
    for (int r = 0; r < p; ++r) {
      EXPECT_EQ(sim.all[r].bytes_received(), mpi.all[r].bytes_received()) << describe(options) << " rank " << r;
      EXPECT_EQ(sim.all[r].pixels_composited(), mpi.all[r].pixels_composited()) << describe(options);
    }
  }
}

TEST(WireFormats, CompactPixelsCostBoundedErrorAndExactlyTheirShareOfBytes) {
  auto comm = make_world_communicator();
  const std::vector<int> order = shuffled_order(comm->size());
  const auto run = [&](WireFormat wire, const char* method) {
    return composite(*comm, subimage<RGBA32>(comm->rank(), 64, 48, false),
                     CompositeOptions{parse_method(method), order, Remainder::telescope, {}, wire});
  };
  const auto native = run(WireFormat::native, "bs");
  const auto half = run(WireFormat::half, "bs");
  const auto bytes8 = run(WireFormat::rgba8, "bs");
  const auto half_brc = run(WireFormat::half, "bsbrc");
  if (comm->rank() != 0) return;
  EXPECT_EQ(half.summary.m_max * 2, native.summary.m_max);
  EXPECT_EQ(bytes8.summary.m_max * 4, native.summary.m_max);
  // Each stage rounds what it receives, colour and opacity alike: (f + e) over b moves the
  // result by at most e (1 + b), twice the rounding of one channel.
  const double stages = std::ceil(std::log2(std::max(2, comm->size())));
  EXPECT_LE(max_difference(half.image, native.image), stages * 2 * std::ldexp(1.0, -11));
  EXPECT_LE(max_difference(bytes8.image, native.image), stages * 2 * 0.5 / 255 + 1e-6);
  EXPECT_LE(max_difference(half_brc.image, half.image), 1e-5);
  if (comm->size() > 1) {
    EXPECT_GT(max_difference(bytes8.image, native.image), 0.0);  // the narrowing really happened
  }
}

TEST(AdaptiveEncoding, NeverReceivesMoreThanRectangleOrRectangleRunLength) {
  auto comm = make_world_communicator();
  const std::vector<int> order = shuffled_order(comm->size());
  for (const char* schedule : {"bs", "bsi", "bsir", "radixk", "direct"})
    for (bool blank_ranks : {false, true}) {
      const auto run = [&](const char* encoding) {
        const std::string name = std::string(schedule) + "-" + encoding;
        return composite(*comm, subimage<GA64>(comm->rank(), 64, 48, blank_ranks), {parse_method(name), order});
      };
      const auto br = run("br"), brc = run("brc"), adaptive = run("auto");
      if (comm->rank() != 0) continue;
      for (int r = 0; r < comm->size(); ++r)
        for (std::size_t k = 0; k < adaptive.all[r].stages.size(); ++k) {
          EXPECT_LE(adaptive.all[r].stages[k].bytes_received,
                    std::min(br.all[r].stages[k].bytes_received, brc.all[r].stages[k].bytes_received))
              << schedule << " rank " << r << " stage " << k;
        }
      EXPECT_EQ(max_difference(adaptive.image, br.image), 0.0);
    }
}

TEST(CompositeStatistics, BinarySwapReceivesExactlyTheFormula) {
  auto comm = make_world_communicator();
  if ((comm->size() & (comm->size() - 1)) != 0) GTEST_SKIP() << "the formula is for powers of two";
  const std::int64_t w = 64, h = 64;
  const double p = comm->size();
  const auto bs = composite(*comm, random_sparse_image<GA64>(w, h, 7u + comm->rank()), {parse_method("bs"), {}});
  if (comm->rank() != 0) return;
  const auto expected = static_cast<std::int64_t>(16.0 * static_cast<double>(w * h) * (1.0 - 1.0 / p));
  EXPECT_EQ(bs.summary.m_max, expected);
  for (const RankStats& r : bs.all) {
    EXPECT_EQ(r.bytes_received(), expected);
    EXPECT_EQ(r.bytes_sent(), expected);
    EXPECT_EQ(r.pixels_composited(), expected / 16);
    EXPECT_EQ(r.stages.size(), static_cast<std::size_t>(std::log2(p)));
  }
  std::int64_t sent = 0;
  for (const RankStats& r : bs.all) sent += r.bytes_sent();
  EXPECT_EQ(bs.summary.bytes_sent, sent);
}

TEST(CompositeStatistics, SparseMethodsNeverReceiveMoreThanBinarySwapPlusHeaders) {
  auto comm = make_world_communicator();
  if ((comm->size() & (comm->size() - 1)) != 0) GTEST_SKIP() << "compared with binary-swap on powers of two";
  const std::int64_t w = 64, h = 48;
  const auto stages = static_cast<std::int64_t>(std::log2(comm->size()));
  const auto run = [&](const char* name) {
    return composite(*comm, random_sparse_image<GA64>(w, h, 300u + comm->rank()), {parse_method(name), {}}).summary.m_max;
  };
  const std::int64_t bs = run("bs");
  const std::int64_t bsbr = run("bsbr"), bsbrc = run("bsbrc"), bslc = run("bslc");
  if (comm->rank() != 0) return;
  EXPECT_LE(bsbr, bs + stages * 8);
  EXPECT_LE(bsbrc, bs + stages * 8);
  EXPECT_LE(bslc, bs);
  if (comm->size() > 1) {
    EXPECT_LT(bsbrc, bs);  // these images are sparse: the sparse methods must gain something
    EXPECT_LT(bslc, bs);
  }
}

TEST(CompositeErrors, RefusesABadOrderOnEveryRank) {
  auto comm = make_world_communicator();
  std::vector<int> order(static_cast<std::size_t>(comm->size()), 0);
  if (comm->size() == 1) order = {1};
  EXPECT_THROW(composite(*comm, Image<GA32>(4, 4), {parse_method("bs"), order}), std::invalid_argument);
}

}  // namespace
}  // namespace sortlast
