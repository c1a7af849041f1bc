// The simulator's memory saving: blank pages go back to the system and nothing else changes.
#include <gtest/gtest.h>

#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <numeric>
#include <vector>

#include "sortlast/composite/layout.hpp"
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

// Parts by content move no pixel that lies where its rank keeps it: at P = 2 with each rank's
// pixels in the half the fixed choice gives the other, every pixel travels in round 1 with fixed
// parts (each rank composites all of the other's) and none with parts by content, and the image
// is the same, bit for bit, for every encoding that sends some pixels only.
TEST(Simulator, PartsByContentCompositeNothingWhereEachRankKeepsItsOwn) {
  constexpr std::int64_t w = 96, h = 40;
  const auto blob = [&](std::int64_t x0, std::int64_t x1, float a) {
    Image<RGBA32> image(w, h);
    for (std::int64_t y = 3; y < 37; ++y)
      for (std::int64_t x = x0; x < x1; ++x) image.at(x, y) = RGBA32{{0.5f * a, 0.25f * a, 0.1f * a, a}};
    return image;
  };
  const std::int64_t area[2] = {(90 - 50) * 34, (44 - 4) * 34};  // rank 0 right of the middle, rank 1 left
  for (const char* name : {"radixk-brc", "radixk-br", "radixk-rle", "radixk-auto", "direct-brc"}) {
    CompositeOptions options{parse_method(name), {}};
    SimulationResult<RGBA32> results[2];
    for (const PartChoice parts : {PartChoice::fixed, PartChoice::content}) {
      options.parts = parts;
      std::vector<Image<RGBA32>> subimages;
      subimages.push_back(blob(50, 90, 0.5f));
      subimages.push_back(blob(4, 44, 0.75f));
      SimulationResult<RGBA32>& got = results[parts == PartChoice::content];
      got = simulate(std::move(subimages), options);
      for (int r = 0; r < 2; ++r)
        EXPECT_EQ(got.all[static_cast<std::size_t>(r)].stages.at(0).pixels_composited, parts == PartChoice::content ? 0 : area[1 - r])
            << name << " rank " << r << " parts " << part_choice_name(parts);
    }
    EXPECT_EQ(testing::max_difference(results[0].image, results[1].image), 0.0) << name;
    options.parts = PartChoice::automatic;
    EXPECT_TRUE(parts_by_content(options)) << name;
  }
  EXPECT_FALSE(parts_by_content({parse_method("radixk-full"), {}}));
  EXPECT_FALSE(parts_by_content({parse_method("bsbrc"), {}}));
  CompositeOptions bad{parse_method("bsbrc"), {}};
  bad.parts = PartChoice::content;
  EXPECT_THROW(parts_by_content(bad), std::invalid_argument);
  EXPECT_EQ(parse_part_choice("content"), PartChoice::content);
  EXPECT_THROW(parse_part_choice("nearest"), std::invalid_argument);
}

// The interleaved schedules spread an object clustered in a few rows over every rank, by pixels
// (bsi) or by rows (bslc, bsir); the halves schedule leaves the ranks whose tiles miss it idle.
// Eight ranks draw the same block over the top quarter of the image; each rank's pixels
// composited in all rounds, and in the last, are counted.
TEST(Simulator, InterleavedSchedulesBalanceAnObjectInFewRows) {
  constexpr std::int64_t w = 64, h = 64;
  constexpr int ranks = 8;
  for (const char* name : {"bslc", "bsir-brc", "bsi-rle", "bsi-brc", "bsbrc"}) {
    std::vector<Image<RGBA32>> subimages;
    for (int r = 0; r < ranks; ++r) {
      Image<RGBA32> image(w, h);
      for (std::int64_t y = 0; y < h / 4; ++y)
        for (std::int64_t x = 0; x < w; ++x) image.at(x, y) = RGBA32{{0.1f, 0.1f, 0.1f, 0.25f}};
      subimages.push_back(std::move(image));
    }
    const SimulationResult<RGBA32> got = simulate(std::move(subimages), {parse_method(name), {}});
    std::vector<std::int64_t> work, last;
    for (const RankStats& rank : got.all) {
      std::int64_t n = 0;
      for (const StageStats& stage : rank.stages) n += stage.pixels_composited;
      work.push_back(n);
      last.push_back(rank.stages.back().pixels_composited);
    }
    const auto [least, most] = std::minmax_element(work.begin(), work.end());
    const auto [least_last, most_last] = std::minmax_element(last.begin(), last.end());
    if (std::string(name) == "bsbrc") {
      EXPECT_EQ(*least_last, 0) << name;  // the premise: the block leaves a halves tile idle
    } else {
      EXPECT_EQ(*least, *most) << name;  // every rank composites as many of the block's pixels
      EXPECT_EQ(*least_last, *most_last) << name;
      EXPECT_GT(*least_last, 0) << name;
    }
  }
}

// The interleaved schedule with full or rle runs on the pixels reordered once: every region of
// the plan a rank works on is one contiguous range of the reordered row, holding exactly the
// pixels of the region it replaces, and the final pieces of all ranks tile the row; the
// rectangle encodings keep the image's own order.
TEST(ReorderedPlan, EveryRegionIsOneRangeOfTheReorderedRow) {
  const std::int64_t w = 37, h = 11, n = w * h;
  for (int ranks = 1; ranks <= 9; ++ranks) {
    std::vector<int> order(static_cast<std::size_t>(ranks));
    std::iota(order.begin(), order.end(), 0);
    std::reverse(order.begin(), order.begin() + ranks / 2);
    for (Remainder remainder : {Remainder::telescope, Remainder::fold}) {
      const std::vector<Plan> plans = make_plans({ScheduleKind::interleaved, remainder}, w, h, order);
      const std::int64_t classes = std::bit_floor(static_cast<unsigned>(ranks));
      const InterleavedLayout layout(n, classes);
      std::vector<int> owner(static_cast<std::size_t>(n), -1);
      for (int r = 0; r < ranks; ++r) {
        const Plan& plan = plans[static_cast<std::size_t>(r)];
        ASSERT_EQ(plan.interleave_classes, classes);
        EXPECT_EQ(runs_reordered(plan, EncodingKind::run_length), ranks > 1);
        EXPECT_EQ(runs_reordered(plan, EncodingKind::full), ranks > 1);
        for (EncodingKind rect : {EncodingKind::rect, EncodingKind::rect_run_length, EncodingKind::adaptive})
          EXPECT_FALSE(runs_reordered(plan, rect));
        const Plan row = reordered_plan(plan, layout, w, h);
        ASSERT_EQ(row.rounds.size(), plan.rounds.size());
        const auto check = [&](const Region& original, const Region& range) {
          if (is_empty(original)) {
            EXPECT_TRUE(is_empty(range));
            return;
          }
          EXPECT_EQ(range.stride, 1);
          EXPECT_EQ(range.rect.y0, 0);
          EXPECT_EQ(range.rect.y1, 1);
          EXPECT_GE(range.rect.x0, 0);
          EXPECT_LE(range.rect.x1, n);
          EXPECT_EQ(range.rect.width(), pixel_count(original, w)) << ranks << " rank " << r;
          const auto [first, last] = layout.range(original.phase, original.stride);
          EXPECT_EQ(range.rect.x0, first);
          EXPECT_EQ(range.rect.x1, last);
        };
        for (std::size_t k = 0; k < plan.rounds.size(); ++k) {
          for (std::size_t i = 0; i < plan.rounds[k].sends.size(); ++i) {
            EXPECT_EQ(row.rounds[k].sends[i].peer, plan.rounds[k].sends[i].peer);
            check(plan.rounds[k].sends[i].region, row.rounds[k].sends[i].region);
          }
          for (std::size_t i = 0; i < plan.rounds[k].receives.size(); ++i)
            check(plan.rounds[k].receives[i].region, row.rounds[k].receives[i].region);
          check(plan.rounds[k].keep, row.rounds[k].keep);
        }
        check(plan.result, row.result);
        for (std::int64_t j = row.result.rect.x0; j < row.result.rect.x1; ++j) {
          EXPECT_EQ(owner[static_cast<std::size_t>(j)], -1) << "position " << j << " owned twice";
          owner[static_cast<std::size_t>(j)] = r;
        }
      }
      EXPECT_EQ(std::count(owner.begin(), owner.end(), -1), 0) << ranks << " ranks";
    }
  }
}

// The rank compositor's layout: identity for the rectangle encodings (the rounds run on the
// image itself), interleaved for full and rle, where a subimage mapped into the row and every
// rank's final piece mapped out again gives the subimage back, frame after frame into the same
// row (what the last frame left is cleared), with each piece where in_buffer() says.
TEST(Layout, MapsSubimagesInAndTheirPiecesOutInImageOrder) {
  const std::int64_t w = 37, h = 11;
  for (int ranks : {2, 3, 4, 6, 8}) {
    std::vector<int> order(static_cast<std::size_t>(ranks));
    std::iota(order.begin(), order.end(), 0);
    const std::vector<Plan> plans = make_plans({ScheduleKind::interleaved, Remainder::telescope}, w, h, order);
    Image<RGBA32> image(w, h);
    Layout<RGBA32> identity;
    EXPECT_FALSE(identity.choose(plans[0], EncodingKind::rect_run_length, w, h));
    EXPECT_FALSE(identity.interleaved());
    EXPECT_EQ(&identity.buffer(image), &image);
    EXPECT_EQ(identity.in_buffer(plans[0].result), plans[0].result);
    EXPECT_EQ(&identity.rounds_plan(plans[0]), &plans[0]);

    Layout<RGBA32> layout;
    EXPECT_TRUE(layout.choose(plans[0], EncodingKind::run_length, w, h));
    ASSERT_TRUE(layout.interleaved());
    EXPECT_EQ(layout.buffer_width(), w * h);
    EXPECT_EQ(layout.buffer_height(), 1);
    Layout<RGBA32> other;  // shares the class table, and has a row of its own
    EXPECT_TRUE(other.choose(plans[1], EncodingKind::full, w, h, &layout));
    EXPECT_NE(&other.buffer(image), &layout.buffer(image));
    EXPECT_FALSE(layout.choose(plans[0], EncodingKind::run_length, w, h));  // keeps its row
    Rect row_dirty;
    for (const std::uint32_t seed : {3u, 4u, 5u}) {
      const Image<RGBA32> subimage = testing::random_sparse_image<RGBA32>(w, h, seed * 10u + static_cast<std::uint32_t>(ranks));
      PixelPasses passes;
      const auto start = layout.map_in(image, subimage.data(), image.bounds(), 0, Rect{}, row_dirty, passes);
      EXPECT_EQ(start.source, nullptr);
      EXPECT_EQ(passes.bounds_scanned, w * h);
      row_dirty = start.bounds;
      Image<RGBA32> back(w, h);
      for (int r = 0; r < ranks; ++r) {
        const Region& piece = plans[static_cast<std::size_t>(r)].result;
        if (r == 0) {
          EXPECT_EQ(layout.in_buffer(piece), layout.rounds_plan(plans[0]).result);
        }
        layout.map_out(piece, image, back, passes);
      }
      EXPECT_EQ(testing::max_difference(back, subimage), 0.0) << ranks << " ranks, seed " << seed;
      EXPECT_EQ(passes.reordered, w * h);
    }
  }
}

}  // namespace
}  // namespace sortlast
