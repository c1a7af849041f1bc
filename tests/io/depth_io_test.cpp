// Depth images (rgbaz32) through .npy and PNG: +inf is a valid depth (the background), NaN and
// -inf are not; blank pixels come in as all zero and go out as (0, 0, 0, 0, +inf).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "io_test_support.hpp"
#include "sortlast/io/image_io.hpp"

namespace sortlast {
namespace {

using test::array_of;
using test::error_of;
using test::values_of;

constexpr float kInf = std::numeric_limits<float>::infinity();

TEST(DepthNpy, ReadsFragmentsAndClearsBlankPixels) {
  const std::vector<float> v = {0.1f, 0.2f, 0.3f, 0.5f, -2.0f,   // a fragment at a negative depth
                                0.4f, 0.4f, 0.4f, 0.0f, 3.0f,    // blank: opacity 0
                                0.4f, 0.4f, 0.4f, 1.0f, kInf};   // blank: background depth
  const Image<RGBAZ32> image = image_from_npy<RGBAZ32>(array_of(NpyType::float32, {1, 3, 5}, v), "z.npy");
  EXPECT_EQ(image.at(0, 0), (RGBAZ32{{0.1f, 0.2f, 0.3f, 0.5f, -2.0f}}));
  EXPECT_EQ(image.at(1, 0), RGBAZ32{});
  EXPECT_EQ(image.at(2, 0), RGBAZ32{});
  const NpyArray out = npy_from_image(image, NpyType::float32);
  EXPECT_EQ(out.shape, (std::vector<std::int64_t>{1, 3, 5}));
  EXPECT_EQ(values_of<float>(out), (std::vector<float>{0.1f, 0.2f, 0.3f, 0.5f, -2.0f, 0, 0, 0, 0, kInf, 0, 0, 0, 0, kInf}));
  const NpyArray wide = npy_from_image(image, NpyType::float64);
  EXPECT_EQ(values_of<double>(wide)[9], std::numeric_limits<double>::infinity());
}

TEST(DepthNpy, RefusesNaNAndMinusInfinityDepths) {
  const std::vector<float> nan = {0.1f, 0.1f, 0.1f, 0.5f, std::nanf("")};
  EXPECT_EQ(error_of([&] { image_from_npy<RGBAZ32>(array_of(NpyType::float32, {1, 1, 5}, nan), "n.npy"); }),
            "n.npy: channel 4 of pixel (x 0, y 0) is NaN");
  const std::vector<float> minus = {0.1f, 0.1f, 0.1f, 0.5f, -kInf};
  EXPECT_EQ(error_of([&] { image_from_npy<RGBAZ32>(array_of(NpyType::float32, {1, 1, 5}, minus), "m.npy"); }),
            "m.npy: channel 4 of pixel (x 0, y 0) is infinite");
  const std::vector<float> colour = {kInf, 0.1f, 0.1f, 0.5f, 1.0f};
  EXPECT_NE(error_of([&] { image_from_npy<RGBAZ32>(array_of(NpyType::float32, {1, 1, 5}, colour), "c.npy"); }),
            "");
}

TEST(DepthNpy, ValueChecksKnowTheOpacityAndDepthChannels) {
  // Depth may be any number or +inf; opacity (channel 3) must stay in [0, 1].
  NpyArray fine = array_of(NpyType::float32, {1, 2, 5}, std::vector<float>{0.1f, 0.1f, 0.1f, 0.5f, -7.0f, 0, 0, 0, 0, kInf});
  EXPECT_EQ(check_pixel_values(fine, "f.npy", false), 0);
  NpyArray opacity = array_of(NpyType::float32, {1, 1, 5}, std::vector<float>{0.1f, 0.1f, 0.1f, 1.5f, 1.0f});
  EXPECT_EQ(error_of([&] { check_pixel_values(opacity, "o.npy", false); }),
            "o.npy: channel 3 (opacity) of pixel (x 0, y 0) is 1.5, above 1 (--sanitize clamps such values)");
  NpyArray depth = array_of(NpyType::float32, {1, 2, 5},
                            std::vector<float>{0.1f, 0.1f, 0.1f, 0.5f, std::nanf(""), 0.1f, 0.1f, 0.1f, 0.5f, -kInf});
  EXPECT_EQ(error_of([&] { check_pixel_values(depth, "d.npy", false); }),
            "d.npy: channel 4 (depth) of pixel (x 0, y 0) is NaN (--sanitize clamps such values)");
  EXPECT_EQ(check_pixel_values(depth, "d.npy", true), 2);
  const std::vector<float> fixed = values_of<float>(depth);
  EXPECT_EQ(fixed[4], kInf);
  EXPECT_EQ(fixed[9], std::numeric_limits<float>::lowest());
}

TEST(DepthNpy, FiveChannelsMeanRgbaz32) {
  NpyArray a;
  a.type = NpyType::float32;
  a.shape = {1, 1, 5};
  EXPECT_EQ(default_format_for(a, "a"), PixelFormat::rgbaz32);
  a.type = NpyType::float64;
  EXPECT_EQ(default_format_for(a, "a"), PixelFormat::rgbaz32);
  a.type = NpyType::uint8;
  EXPECT_EQ(error_of([&] { default_format_for(a, "u.npy"); }),
            "u.npy: uint8 image of shape (1, 1, 5) is not supported (depth images are float)");
}

TEST(DepthDisplay, ShowsTheColourOverTheBackground) {
  Image<RGBAZ32> image(2, 1);
  image.at(0, 0) = {{0.5f, 0.0f, 0.0f, 0.5f, 1.0f}};  // half-covering red; its depth plays no part
  EXPECT_EQ(display_rgb(image, {0.0, 0.0, 1.0}), (std::vector<std::uint8_t>{128, 0, 128, 0, 0, 255}));
}

}  // namespace
}  // namespace sortlast
