#include <gtest/gtest.h>

#include <set>

#include "sortlast/image/interleaved_layout.hpp"
#include "sortlast/image/region.hpp"

namespace sortlast {
namespace {

// Every pixel index the spans of `region` within `clip` visit, in order.
std::vector<std::int64_t> visited(const Region& region, const Rect& clip, std::int64_t width) {
  std::vector<std::int64_t> out;
  for_each_span(region, clip, width, [&](const Span& s) {
    for (std::int64_t i = 0; i < s.count; ++i) out.push_back(s.start + i * s.step);
  });
  return out;
}

// The same by brute force from the definition.
std::vector<std::int64_t> expected(const Region& region, const Rect& clip, std::int64_t width) {
  std::vector<std::int64_t> out;
  const Rect r = intersect(region.rect, clip);
  for (std::int64_t y = r.y0; y < r.y1; ++y)
    for (std::int64_t x = r.x0; x < r.x1; ++x)
      if ((region.rows ? y : y * width + x) % region.stride == region.phase) out.push_back(y * width + x);
  return out;
}

// Regions of pixels and of rows (stride 1 only of pixels, as schedules make them).
TEST(RegionTest, SpansMatchTheDefinition) {
  const std::int64_t width = 13, height = 7;
  for (bool rows : {false, true})
    for (std::int64_t stride : {1, 2, 3, 4, 8, 16, 32, 64, 128})
      for (std::int64_t phase = 0; phase < stride; phase += std::max<std::int64_t>(1, stride / 5))
        for (const Rect clip : {Rect{0, 0, width, height}, Rect{2, 1, 11, 6}, Rect{5, 3, 6, 4}, Rect{}}) {
          const Region region{{0, 0, width, height}, phase, stride, rows && stride > 1};
          const std::vector<std::int64_t> want = expected(region, clip, width);
          EXPECT_EQ(visited(region, clip, width), want) << stride << " " << phase << " rows " << rows;
          EXPECT_EQ(pixel_count(region, clip, width), static_cast<std::int64_t>(want.size()))
              << stride << " " << phase << " rows " << rows;
        }
}

TEST(RegionTest, SubRectangleOfAnImage) {
  const Region region{{3, 2, 7, 5}, 0, 1};
  const auto v = visited(region, region.rect, 10);
  ASSERT_EQ(v.size(), 12u);
  EXPECT_EQ(v.front(), 23);
  EXPECT_EQ(v.back(), 46);
  EXPECT_EQ(pixel_count(region, 10), 12);
}

TEST(RectTest, IntersectAndUnite) {
  EXPECT_EQ(intersect(Rect{0, 0, 4, 4}, Rect{2, 2, 6, 6}), (Rect{2, 2, 4, 4}));
  EXPECT_TRUE(intersect(Rect{0, 0, 2, 2}, Rect{3, 3, 4, 4}).empty());
  EXPECT_EQ(unite(Rect{}, Rect{1, 1, 2, 2}), (Rect{1, 1, 2, 2}));
  EXPECT_EQ(unite(Rect{0, 0, 1, 1}, Rect{3, 2, 4, 5}), (Rect{0, 0, 4, 5}));
  EXPECT_TRUE((Rect{1, 1, 5, 5}.contains(Rect{2, 2, 3, 3})));
  EXPECT_FALSE((Rect{1, 1, 5, 5}.contains(Rect{0, 2, 3, 3})));
}

}  // namespace
}  // namespace sortlast

namespace sortlast {
namespace {

// Every class modulo 2^k (2^k dividing S) is one range of the reordered buffer holding exactly
// that class's pixels, in increasing index for the finest classes (k = log2 S); halving the
// stride splits a range into two consecutive ones; reorder then restore gives back the image;
// odd sizes and N < S included.
TEST(InterleavedLayout, ClassesAreContiguousRangesAndReorderingIsUndone) {
  for (const std::int64_t n : {std::int64_t{1}, std::int64_t{5}, std::int64_t{77 * 31}, std::int64_t{64}}) {
    for (const std::int64_t s : {1, 2, 8, 64}) {
      const InterleavedLayout layout(n, s);
      Image<GA32> image(n, 1), reordered(n, 1), back(n, 1);
      for (std::int64_t i = 0; i < n; ++i)
        image.at(i, 0) = GA32{{static_cast<float>(i + 1), i % 3 == 0 ? 0.0f : 1.0f}};
      layout.reorder(image, reordered);
      for (std::int64_t stride = 1; stride <= s; stride *= 2)
        for (std::int64_t phase = 0; phase < stride; ++phase) {
          const auto [first, last] = layout.range(phase, stride);
          std::set<std::int64_t> held;
          for (std::int64_t j = first; j < last; ++j) {
            const auto index = static_cast<std::int64_t>(reordered.at(j, 0).c[0]) - 1;
            ASSERT_EQ(index % stride, phase) << n << " " << s << " " << phase << "/" << stride;
            if (stride == s) {
              ASSERT_EQ(index, phase + (j - first) * stride);
            }
            held.insert(index);
          }
          EXPECT_EQ(static_cast<std::int64_t>(held.size()), n > phase ? (n - 1 - phase) / stride + 1 : 0);
          if (stride < s) {
            EXPECT_EQ(layout.range(phase, 2 * stride).first, first);
            EXPECT_EQ(layout.range(phase, 2 * stride).second, layout.range(phase + stride, 2 * stride).first);
            EXPECT_EQ(layout.range(phase + stride, 2 * stride).second, last);
          }
        }
      layout.restore(reordered, 0, n, back);
      for (std::int64_t i = 0; i < n; ++i) ASSERT_EQ(back.at(i, 0), image.at(i, 0));
    }
  }
  EXPECT_THROW(InterleavedLayout(10, 3), std::invalid_argument);
  EXPECT_THROW(InterleavedLayout(10, 4).range(0, 8), std::invalid_argument);
  EXPECT_THROW(InterleavedLayout(10, 4).range(2, 2), std::invalid_argument);
}

// Frame after frame into one row: reorder_range of the rows [y0, y1) of an image, clearing what
// the frame before left (the range it returned), equals reorder of the image into a blank row;
// restore returns the range of the non-blank pixels it wrote.
TEST(InterleavedLayout, ReorderingFramesIntoOneRowClearsWhatTheLastLeft) {
  const std::int64_t w = 29, h = 13, n = w * h;
  for (const std::int64_t s : {2, 4, 16}) {
    const InterleavedLayout layout(n, s);
    Image<GA32> row(n, 1);
    std::pair<std::int64_t, std::int64_t> dirty{0, 0};
    const std::pair<std::int64_t, std::int64_t> frames[] = {{0, 13}, {3, 7}, {5, 6}, {0, 0}, {9, 13}, {1, 12}};
    for (const auto& [y0, y1] : frames) {
      Image<GA32> image(w, h);
      for (std::int64_t y = y0; y < y1; ++y)
        for (std::int64_t x = 0; x < w; ++x)
          if ((x + y) % 3 != 0) image.at(x, y) = GA32{{static_cast<float>(x + y * w + 1), 1.0f}};
      const auto held = layout.reorder_range(image.data(), y0 * w, y1 * w, dirty.first, dirty.second, row.data());
      Image<GA32> expected(n, 1);
      layout.reorder(image, expected);
      for (std::int64_t j = 0; j < n; ++j) ASSERT_EQ(row.at(j, 0), expected.at(j, 0)) << s << " rows " << y0 << ".." << y1;
      for (std::int64_t j = 0; j < n; ++j) {
        if (j < held.first || j >= held.second) {
          ASSERT_TRUE(is_blank(row.at(j, 0)));
        }
      }
      if (y1 > y0) {
        EXPECT_GE(held.second - held.first, (y1 - y0) * w);
      } else {
        EXPECT_EQ(held, (std::pair<std::int64_t, std::int64_t>{0, 0}));
      }
      dirty = held;
      // The second half of the row back in image order: the range returned holds exactly the
      // non-blank pixels written.
      Image<GA32> back(w, h);
      const auto written = layout.restore(row, n / 2, n, back);
      std::int64_t lo = n, hi = 0;
      for (std::int64_t i = 0; i < n; ++i)
        if (!is_blank(back.data()[i])) {
          lo = std::min(lo, i);
          hi = i + 1;
        }
      if (hi > lo) {
        EXPECT_EQ(written, (std::pair<std::int64_t, std::int64_t>{lo, hi}));
      } else {
        EXPECT_EQ(written, (std::pair<std::int64_t, std::int64_t>{0, 0}));
      }
    }
  }
}

}  // namespace
}  // namespace sortlast
