// The depth pixel rgbaz32 and the depth operator: blank test, nearest-wins with ties to the pixel
// in front, the operator each format takes, and the two forms of a blank pixel.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <limits>

#include "sortlast/image/image.hpp"

namespace sortlast {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

TEST(DepthPixel, BlankWhenOpacityIsZeroOrDepthIsBackground) {
  EXPECT_TRUE(is_blank(RGBAZ32{}));                                  // all zero bytes (opacity 0)
  EXPECT_TRUE(is_blank(RGBAZ32{{0.3f, 0.2f, 0.1f, 0.0f, 2.0f}}));   // opacity 0, any colour and depth
  EXPECT_TRUE(is_blank(RGBAZ32{{0.3f, 0.2f, 0.1f, 0.5f, kInf}}));   // background depth
  EXPECT_TRUE(is_blank(RGBAZ32{{0.0f, 0.0f, 0.0f, -0.0f, 1.0f}}));  // -0 is zero
  EXPECT_TRUE(is_blank(RGBAZ32{{0.1f, 0.1f, 0.1f, 1.0f, std::nanf("")}}));  // NaN depth counts as +inf
  EXPECT_FALSE(is_blank(RGBAZ32{{0.0f, 0.0f, 0.0f, 1.0f, 0.0f}}));  // opaque black at depth 0
  EXPECT_FALSE(is_blank(RGBAZ32{{0.1f, 0.1f, 0.1f, 0.5f, -3.0f}}));
}

TEST(DepthPixel, BlockSearchesUseTheDepthBlankTest) {
  Image<RGBAZ32> image(100, 1);
  for (std::int64_t x = 0; x < 100; ++x) image.at(x, 0) = {{0.5f, 0.5f, 0.5f, 0.0f, 1.0f}};  // blank, not zero
  image.at(61, 0) = {{0.1f, 0.0f, 0.0f, 0.25f, 7.0f}};
  image.at(70, 0) = {{0.1f, 0.0f, 0.0f, 0.25f, kInf}};  // blank
  EXPECT_FALSE(all_blank(image.data(), 100));
  EXPECT_TRUE(all_blank(image.data(), 61));
  EXPECT_EQ(first_nonblank(image.data(), 100), 61);
  EXPECT_EQ(end_of_nonblank(image.data(), 100), 62);
  EXPECT_EQ(first_blank(image.data() + 61, 39), 1);
  EXPECT_EQ(count_nonblank(image), 1);
  EXPECT_EQ(bounding_rect(image), (Rect{61, 0, 62, 1}));
}

TEST(DepthOperator, NearerWinsAndTiesGoToTheFront) {
  const RGBAZ32 near{{0.1f, 0.2f, 0.3f, 1.0f, 1.0f}}, far{{0.4f, 0.5f, 0.6f, 0.5f, 2.0f}};
  EXPECT_EQ(nearest(near, far), near);
  EXPECT_EQ(nearest(far, near), near);
  const RGBAZ32 tie{{0.9f, 0.9f, 0.9f, 0.9f, 1.0f}};
  EXPECT_EQ(nearest(near, tie), near);
  EXPECT_EQ(nearest(tie, near), tie);
  const RGBAZ32 zero{{0.2f, 0.0f, 0.0f, 1.0f, 0.0f}}, minus_zero{{0.0f, 0.3f, 0.0f, 1.0f, -0.0f}};
  EXPECT_EQ(nearest(minus_zero, zero), minus_zero);  // equal depths
  EXPECT_EQ(composite_pixels(far, near), near);      // the decoders' entry point takes the depth operator
  EXPECT_EQ(composite_pixels(tie, near), tie);
}

TEST(DepthOperator, BlankNeverWins) {
  const RGBAZ32 far{{0.4f, 0.5f, 0.6f, 0.5f, 1e30f}};
  for (const RGBAZ32 blank : {RGBAZ32{}, RGBAZ32{{0.3f, 0.3f, 0.3f, 0.0f, -5.0f}}, RGBAZ32{{0.3f, 0.3f, 0.3f, 1.0f, kInf}}}) {
    EXPECT_EQ(nearest(blank, far), far);
    EXPECT_EQ(nearest(far, blank), far);
  }
  EXPECT_EQ(nearest(RGBAZ32{}, RGBAZ32{}), RGBAZ32{});
}

TEST(DepthOperator, ColourFormatsKeepOver) {
  const RGBA32 front{{0.2f, 0.2f, 0.2f, 0.5f}}, back{{0.4f, 0.0f, 0.0f, 1.0f}};
  EXPECT_EQ(composite_pixels(front, back), over(front, back));
  EXPECT_EQ(operator_of<RGBA32>, Operator::over);
  EXPECT_EQ(operator_of<RGBAZ32>, Operator::depth);
}

TEST(DepthPixel, ClearAndMarkBlankPixels) {
  RGBAZ32 p[4] = {{{0.5f, 0.5f, 0.5f, 0.0f, 1.0f}}, {{0.1f, 0.2f, 0.3f, 0.4f, 5.0f}}, {{0.1f, 0.1f, 0.1f, 1.0f, kInf}},
                  {{-0.0f, 0.0f, 0.0f, 0.0f, 0.0f}}};
  const RGBAZ32 kept = p[1];
  clear_blank_pixels(p, 4);
  EXPECT_EQ(p[0], RGBAZ32{});
  EXPECT_EQ(p[1], kept);
  EXPECT_EQ(p[2], RGBAZ32{});
  EXPECT_EQ(std::bit_cast<std::uint32_t>(p[3].c[0]), 0u);  // -0 cleared to all-zero bytes
  mark_background(p, 4);
  const RGBAZ32 background{{0.0f, 0.0f, 0.0f, 0.0f, kInf}};
  EXPECT_EQ(p[0], background);
  EXPECT_EQ(p[1], kept);
  EXPECT_EQ(p[3], background);
}

TEST(DepthPixel, FormatAndOperatorNames) {
  EXPECT_EQ(parse_format("rgbaz32"), PixelFormat::rgbaz32);
  EXPECT_EQ(format_name(PixelFormat::rgbaz32), "rgbaz32");
  EXPECT_EQ(format_bytes(PixelFormat::rgbaz32), 20u);
  EXPECT_EQ(format_channels(PixelFormat::rgbaz32), 5);
  EXPECT_EQ(format_operator(PixelFormat::rgbaz32), Operator::depth);
  EXPECT_EQ(format_operator(PixelFormat::rgba8), Operator::over);
  EXPECT_EQ(parse_operator("depth"), Operator::depth);
  EXPECT_EQ(operator_name(parse_operator("over")), "over");
  EXPECT_THROW(parse_operator("max"), std::invalid_argument);
}

TEST(DepthPixel, OperatorAndFormatMustAgree) {
  EXPECT_NO_THROW(check_operator(Operator::depth, PixelFormat::rgbaz32));
  EXPECT_NO_THROW(check_operator(Operator::over, PixelFormat::ga64));
  try {
    check_operator(Operator::depth, PixelFormat::rgba32);
    ADD_FAILURE() << "depth with rgba32 accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "operator 'depth' needs rgbaz32 pixels (RGBA + depth, 5 channels), not rgba32 (4 channels)");
  }
  try {
    check_operator(Operator::over, PixelFormat::rgbaz32);
    ADD_FAILURE() << "over with rgbaz32 accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "operator 'over' does not composite rgbaz32 pixels (RGBA + depth): they need operator 'depth'");
  }
}

TEST(DepthPixel, FreshImagesAreBlank) {
  const Image<RGBAZ32> image(300, 300);  // large enough for zero pages
  EXPECT_EQ(count_nonblank(image), 0);
  EXPECT_TRUE(bounding_rect(image).empty());
}

}  // namespace
}  // namespace sortlast
