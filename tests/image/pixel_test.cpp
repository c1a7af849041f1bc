#include <gtest/gtest.h>

#include "sortlast/image/image.hpp"

namespace sortlast {
namespace {

TEST(Over, FloatFollowsTheFormula) {
  const RGBA32 front{{0.2f, 0.1f, 0.0f, 0.4f}}, back{{0.5f, 0.5f, 0.5f, 1.0f}};
  const RGBA32 out = over(front, back);
  EXPECT_FLOAT_EQ(out.c[0], 0.2f + 0.6f * 0.5f);
  EXPECT_FLOAT_EQ(out.c[1], 0.1f + 0.6f * 0.5f);
  EXPECT_FLOAT_EQ(out.c[2], 0.6f * 0.5f);
  EXPECT_FLOAT_EQ(out.c[3], 0.4f + 0.6f * 1.0f);
}

TEST(Over, BlankIsTheIdentityOnBothSides) {
  const GA64 p{{0.3, 0.7}}, blank{};
  EXPECT_EQ(over(blank, p), p);
  EXPECT_EQ(over(p, blank), p);
  const RGBA8 q{{10, 20, 30, 40}}, blank8{};
  EXPECT_EQ(over(blank8, q), q);
  EXPECT_EQ(over(q, blank8), q);
}

TEST(Over, Rgba8RoundsToNearest) {
  const RGBA8 front{{0, 0, 0, 128}}, back{{255, 100, 1, 255}};
  const RGBA8 out = over(front, back);
  EXPECT_EQ(out.c[0], 127);  // 127 * 255 / 255
  EXPECT_EQ(out.c[1], 50);   // 127 * 100 / 255 = 49.8
  EXPECT_EQ(out.c[2], 0);    // 127 / 255 = 0.498
  EXPECT_EQ(out.c[3], 255);  // 128 + 127
  const RGBA8 opaque{{9, 8, 7, 255}};
  EXPECT_EQ(over(opaque, back), opaque);
}

TEST(Blank, OnlyAllZeroIsBlank) {
  EXPECT_TRUE(is_blank(GA64{}));
  EXPECT_FALSE(is_blank(GA64{{0.0, 1e-300}}));
  EXPECT_FALSE(is_blank(RGBA32{{1e-30f, 0, 0, 0}}));
  EXPECT_FALSE(is_blank(RGBA8{{0, 0, 1, 0}}));
}

TEST(Formats, NamesAndSizes) {
  for (const char* name : {"ga64", "rgba32", "ga32", "rgba8"}) EXPECT_EQ(format_name(parse_format(name)), name);
  EXPECT_EQ(format_bytes(PixelFormat::ga64), 16u);
  EXPECT_EQ(format_bytes(PixelFormat::rgba8), 4u);
  EXPECT_EQ(format_channels(PixelFormat::ga32), 2);
  EXPECT_THROW(parse_format("rgb"), std::invalid_argument);
}

TEST(BoundingRect, CoversExactlyTheNonBlankPixels) {
  Image<GA32> image(10, 7);
  EXPECT_TRUE(bounding_rect(image).empty());
  image.at(3, 2) = GA32{{0.5f, 0.5f}};
  EXPECT_EQ(bounding_rect(image), (Rect{3, 2, 4, 3}));
  image.at(8, 6) = GA32{{0.0f, 0.1f}};
  image.at(1, 4) = GA32{{0.1f, 0.0f}};
  EXPECT_EQ(bounding_rect(image), (Rect{1, 2, 9, 7}));
  EXPECT_EQ(bounding_rect(image, Rect{0, 0, 5, 5}), (Rect{1, 2, 4, 5}));
  EXPECT_TRUE(bounding_rect(image, Rect{4, 0, 8, 6}).empty());
}

TEST(ImageTest, RefusesSizesThatOverflow) {
  EXPECT_THROW(Image<RGBA32>(-1, 4), std::invalid_argument);
  EXPECT_THROW(Image<RGBA32>(INT64_C(1) << 40, INT64_C(1) << 40), std::invalid_argument);
}

}  // namespace
}  // namespace sortlast
