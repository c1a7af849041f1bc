// The simulator's memory saving: blank pages go back to the system and nothing else changes.
#include <gtest/gtest.h>

#include <sys/mman.h>
#include <unistd.h>

#include <numeric>
#include <vector>

#include "sortlast/composite/rank_compositor.hpp"
#include "sortlast/composite/simulator.hpp"
#include "test_images.hpp"

namespace sortlast {
namespace {

// How many of the pages under `image` are in memory.
template <class P>
std::size_t resident_pages(const Image<P>& image) {
  const auto page = static_cast<std::size_t>(sysconf(_SC_PAGESIZE));
  const std::size_t bytes = image.pixels().size() * sizeof(P);
  std::vector<unsigned char> in((bytes + page - 1) / page);
  EXPECT_EQ(mincore(const_cast<P*>(image.data()), bytes, in.data()), 0);
  return static_cast<std::size_t>(std::count_if(in.begin(), in.end(), [](unsigned char c) { return c & 1; }));
}

TEST(ReleaseBlankPages, DropsOnlyAllZeroPagesAndKeepsEveryPixel) {
  Image<RGBA32> image(512, 512);  // 4 MiB in pages of its own
  for (RGBA32& p : image.pixels()) p = RGBA32{{0.5f, 0.25f, 0.0f, 0.5f}};  // every page in memory
  const std::size_t all = resident_pages(image);
  for (std::int64_t y = 10; y < 512; ++y)
    for (std::int64_t x = 0; x < 512; ++x) image.at(x, y) = RGBA32{};  // blank below row 10...
  image.at(300, 400) = RGBA32{{0, 0, 0, 1}};  // ...but for one pixel
  image.at(100, 200) = RGBA32{{-0.0f, 0, 0, 0}};  // blank, yet not all zero bytes: its page stays
  const Image<RGBA32> before = image;
  release_blank_pages(image, image.bounds());
  // Counted before anything reads the image: a released page that is read maps the system's
  // zero page, which counts as resident.
  const std::size_t kept = resident_pages(image);
  // 10 rows of 8 KiB = 20 pages, plus the two pages holding the lone pixels.
  EXPECT_LT(kept, all / 10);
  EXPECT_EQ(kept, std::size_t{22}) << "of " << all;
  EXPECT_EQ(testing::max_difference(image, before), 0.0);
  // An area covers the pages its pixels lie on and no others.
  Image<RGBA32> other = before;
  release_blank_pages(other, Rect{0, 500, 512, 512});
  EXPECT_EQ(resident_pages(other), resident_pages(before) - 12 * 2);
}

// Releasing pages changes no image and no byte count, for the encodings that write blank pixels
// (where the simulator releases pages) and a schedule of each kind.
TEST(Simulator, ReleasingBlankPagesChangesNothing) {
  const int ranks = 6;
  std::vector<int> order(ranks);
  std::iota(order.begin(), order.end(), 0);
  std::swap(order[0], order[4]);
  for (const char* name : {"bs", "bsbr", "bs-auto", "bsi-full", "radixk-br", "direct-full", "bsbrc"}) {
    const CompositeOptions options{parse_method(name), order};
    const auto run = [&](PagePolicy pages) {
      std::vector<Image<RGBA32>> subimages;
      for (int r = 0; r < ranks; ++r) subimages.push_back(testing::random_sparse_image<RGBA32>(320, 240, 40 + r));
      return simulate(std::move(subimages), options, pages);
    };
    const auto kept = run(PagePolicy::keep), released = run(PagePolicy::release);
    EXPECT_EQ(testing::max_difference(kept.image, released.image), 0.0) << name;
    EXPECT_EQ(kept.summary.m_max, released.summary.m_max) << name;
    EXPECT_EQ(kept.summary.bytes_sent, released.summary.bytes_sent) << name;
  }
}

// The interleaved schedule with full or rle runs on the pixels reordered once: every region a
// rank compositor works on is one contiguous range of a single row; the rectangle encodings keep
// the image's own layout.
TEST(RankCompositor, InterleavedPlansWorkOnContiguousRanges) {
  const std::vector<int> order{2, 0, 4, 1, 3};
  for (Remainder remainder : {Remainder::telescope, Remainder::fold}) {
    const std::vector<Plan> plans = make_plans({ScheduleKind::interleaved, remainder}, 37, 11, order);
    for (int r = 0; r < 5; ++r) {
      ASSERT_EQ(plans[static_cast<std::size_t>(r)].interleave_classes, 4);
      const Image<GA32> subimage = testing::random_sparse_image<GA32>(37, 11, 9u + static_cast<unsigned>(r));
      RankCompositor<GA32, GA32> rank(subimage, plans[static_cast<std::size_t>(r)], EncodingKind::run_length, r);
      EXPECT_EQ(rank.image().width(), 37 * 11);
      EXPECT_EQ(rank.image().height(), 1);
      for (std::size_t k = 0; k < rank.rounds(); ++k)
        for (const Transfer& t : rank.round(k).sends) {
          EXPECT_EQ(t.region.stride, 1);
          EXPECT_TRUE(is_empty(t.region) || t.region.rect.height() == 1);
        }
      EXPECT_EQ(rank.result(), plans[static_cast<std::size_t>(r)].result);
      RankCompositor<GA32, GA32> with_rect(subimage, plans[static_cast<std::size_t>(r)], EncodingKind::rect, r);
      EXPECT_EQ(with_rect.image().width(), 37);
      EXPECT_EQ(with_rect.round(0), plans[static_cast<std::size_t>(r)].rounds[0]);
    }
  }
}

}  // namespace
}  // namespace sortlast
