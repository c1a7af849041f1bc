#include <gtest/gtest.h>

#include <set>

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
      if ((y * width + x) % region.stride == region.phase) out.push_back(y * width + x);
  return out;
}

TEST(RegionTest, SpansMatchTheDefinition) {
  const std::int64_t width = 13, height = 7;
  for (std::int64_t stride : {1, 2, 3, 4, 8, 16, 32, 64, 128})
    for (std::int64_t phase = 0; phase < stride; phase += std::max<std::int64_t>(1, stride / 5))
      for (const Rect clip : {Rect{0, 0, width, height}, Rect{2, 1, 11, 6}, Rect{5, 3, 6, 4}, Rect{}}) {
        const Region region{{0, 0, width, height}, phase, stride};
        EXPECT_EQ(visited(region, clip, width), expected(region, clip, width)) << stride << " " << phase;
        EXPECT_EQ(pixel_count(region, clip, width), static_cast<std::int64_t>(expected(region, clip, width).size()));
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
