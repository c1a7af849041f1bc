// Every method against the serial reference, on every process count this program is run with.
#include <gtest/gtest.h>
#include <mpi.h>

#include <numeric>

#include "sortlast/comm/mpi_communicator.hpp"
#include "sortlast/composite/compositor.hpp"
#include "test_images.hpp"

namespace sortlast {
namespace {

using sortlast::testing::max_difference;
using sortlast::testing::random_sparse_image;

const char* const kMethods[] = {"bs", "bsbr", "bslc", "bsbrc", "bs-rle", "bsi-full", "bsi-br", "bsi-brc"};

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
    for (const char* name : kMethods) {
      const auto result = composite(*comm, subimage<P>(comm->rank(), w, h, blank_ranks), {parse_method(name), order});
      if (comm->rank() != 0) {
        EXPECT_EQ(result.image.pixel_count(), 0);
        continue;
      }
      ASSERT_EQ(result.image.width(), w);
      ASSERT_EQ(result.image.height(), h);
      EXPECT_LE(max_difference(result.image, reference.image), tolerance<P>()) << name;
      EXPECT_EQ(static_cast<int>(result.all.size()), comm->size());
    }
  }
};

using Formats = ::testing::Types<GA64, RGBA32, GA32, RGBA8>;
TYPED_TEST_SUITE(CompositeAgainstSerial, Formats);

TYPED_TEST(CompositeAgainstSerial, RandomSparseImagesInShuffledOrder) {
  int p = 0;
  MPI_Comm_size(MPI_COMM_WORLD, &p);
  this->check(64, 48, false, shuffled_order(p));
}

TYPED_TEST(CompositeAgainstSerial, OddSizeWithBlankRanks) {
  int p = 0;
  MPI_Comm_size(MPI_COMM_WORLD, &p);
  this->check(77, 31, true, shuffled_order(p));
}

TYPED_TEST(CompositeAgainstSerial, DefaultOrder) {
  int p = 0;
  MPI_Comm_size(MPI_COMM_WORLD, &p);
  std::vector<int> identity(static_cast<std::size_t>(p));
  std::iota(identity.begin(), identity.end(), 0);
  this->check(40, 40, false, identity);
}

TEST(CompositeStatistics, BinarySwapReceivesExactlyTheFormula) {
  auto comm = make_world_communicator();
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
