#include "sortlast/io/image_io.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "io_test_support.hpp"

namespace sortlast {
namespace {

using test::array_of;
using test::values_of;
using test::error_of;

TEST(ImageFromNpy, Float64IntensityOpacity) {
  // shape (2, 3, 2): row y, column x holds (10y + x, 0.5)
  std::vector<double> v;
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 3; ++x) v.insert(v.end(), {10.0 * y + x, 0.5});
  const Image<GA64> image = image_from_npy<GA64>(array_of(NpyType::float64, {2, 3, 2}, v), "ga.npy");
  ASSERT_EQ(image.width(), 3);
  ASSERT_EQ(image.height(), 2);
  EXPECT_EQ(image.at(2, 1), (GA64{{12.0, 0.5}}));
  EXPECT_EQ(image.at(0, 1), (GA64{{10.0, 0.5}}));
}

TEST(ImageFromNpy, ConvertsBetweenFloatWidths) {
  const std::vector<float> f = {0.25f, 0.5f, 0.125f, 1.0f};
  const Image<GA64> wide = image_from_npy<GA64>(array_of(NpyType::float32, {1, 2, 2}, f), "f.npy");
  EXPECT_EQ(wide.at(1, 0), (GA64{{0.125, 1.0}}));
  const std::vector<double> d = {0.1, 0.2, 0.3, 0.4};
  const Image<RGBA32> narrow = image_from_npy<RGBA32>(array_of(NpyType::float64, {1, 1, 4}, d), "d.npy");
  EXPECT_EQ(narrow.at(0, 0), (RGBA32{{0.1f, 0.2f, 0.3f, 0.4f}}));
}

TEST(ImageFromNpy, ToRgba8RoundsClampedValues) {
  const std::vector<double> d = {-0.5, 0.0, 0.5, 1.0, 2.0, 0.2, 1.0 / 255.0, 0.998};
  const Image<RGBA8> image = image_from_npy<RGBA8>(array_of(NpyType::float64, {1, 2, 4}, d), "8.npy");
  EXPECT_EQ(image.at(0, 0), (RGBA8{{0, 0, 128, 255}}));
  EXPECT_EQ(image.at(1, 0), (RGBA8{{255, 51, 1, 254}}));
}

TEST(ImageFromNpy, Uint8Arrays) {
  const std::vector<std::uint8_t> u = {0, 51, 128, 255};
  const NpyArray a = array_of(NpyType::uint8, {1, 1, 4}, u);
  EXPECT_EQ(image_from_npy<RGBA8>(a, "u.npy").at(0, 0), (RGBA8{{0, 51, 128, 255}}));
  EXPECT_EQ(image_from_npy<RGBA32>(a, "u.npy").at(0, 0), (RGBA32{{0.0f, 0.2f, 128.0f / 255.0f, 1.0f}}));
}

TEST(ImageFromNpy, WrongShapesAreRefusedNamingTheFile) {
  const NpyArray rgba = array_of(NpyType::float32, {2, 2, 4}, std::vector<float>(16));
  EXPECT_EQ(error_of([&] { image_from_npy<GA32>(rgba, "image_3.npy"); }),
            "image_3.npy: shape (2, 2, 4) is not an image of shape (height, width, 2) as format ga32 needs");
  const NpyArray flat = array_of(NpyType::float64, {4, 4}, std::vector<double>(16));
  EXPECT_EQ(error_of([&] { image_from_npy<GA64>(flat, "flat.npy"); }),
            "flat.npy: shape (4, 4) is not an image of shape (height, width, 2) as format ga64 needs");
  NpyArray lying = array_of(NpyType::float32, {2, 2, 4}, std::vector<float>(15));
  EXPECT_EQ(error_of([&] { image_from_npy<RGBA32>(lying, "lie.npy"); }),
            "lie.npy: data holds 60 bytes, which does not match shape (2, 2, 4) of float32");
  NpyArray negative = array_of(NpyType::float32, {-2, -2, 4}, std::vector<float>(16));
  EXPECT_NE(error_of([&] { image_from_npy<RGBA32>(negative, "neg.npy"); }).find("neg.npy: "), std::string::npos);
}

TEST(ImageFromNpy, NonFiniteAndOutOfRangeValuesAreRefused) {
  std::vector<double> v(2 * 3 * 2, 0.0);
  v[(1 * 3 + 2) * 2 + 1] = std::nan("");
  EXPECT_EQ(error_of([&] { image_from_npy<GA64>(array_of(NpyType::float64, {2, 3, 2}, v), "n.npy"); }),
            "n.npy: channel 1 of pixel (x 2, y 1) is NaN");
  v[(1 * 3 + 2) * 2 + 1] = 0.0;
  v[0] = -std::numeric_limits<double>::infinity();
  EXPECT_EQ(error_of([&] { image_from_npy<RGBA8>(array_of(NpyType::float64, {1, 3, 4}, v), "i.npy"); }),
            "i.npy: channel 0 of pixel (x 0, y 0) is infinite");
  v[0] = 1e300;
  EXPECT_NE(error_of([&] { image_from_npy<GA32>(array_of(NpyType::float64, {2, 3, 2}, v), "r.npy"); })
                .find("outside the range of ga32"),
            std::string::npos);
}

template <class P>
Image<P> sample_image() {
  Image<P> image(5, 3);
  for (std::int64_t y = 0; y < 3; ++y)
    for (std::int64_t x = 0; x < 5; ++x)
      for (int c = 0; c < P::channels; ++c) {
        using T = typename P::channel_type;
        if constexpr (std::is_same_v<T, std::uint8_t>)
          image.at(x, y).c[c] = static_cast<T>((x * 37 + y * 11 + c * 5) % 256);
        else
          image.at(x, y).c[c] = static_cast<T>(0.1 * static_cast<double>(x) + 0.01 * static_cast<double>(y) +
                                               0.001 * c + 1.0 / 3.0);
      }
  return image;
}

template <class P>
void expect_round_trip(NpyType type) {
  const Image<P> image = sample_image<P>();
  const NpyArray a = npy_from_image(image, type);
  EXPECT_EQ(a.type, type);
  EXPECT_EQ(a.shape, (std::vector<std::int64_t>{3, 5, P::channels}));
  const Image<P> back = image_from_npy<P>(a, "round.npy");
  EXPECT_EQ(back.pixels(), image.pixels()) << format_name(FormatOf<P>::value) << " via " << npy_type_name(type);
}

TEST(NpyFromImage, RoundTripsForEveryFormat) {
  expect_round_trip<GA64>(NpyType::float64);
  expect_round_trip<RGBA32>(NpyType::float32);
  expect_round_trip<RGBA32>(NpyType::float64);
  expect_round_trip<GA32>(NpyType::float32);
  expect_round_trip<GA32>(NpyType::float64);
  expect_round_trip<RGBA8>(NpyType::float32);
  expect_round_trip<RGBA8>(NpyType::float64);
  expect_round_trip<RGBA8>(NpyType::uint8);
}

TEST(NpyFromImage, Layout) {
  Image<GA64> image(2, 1);
  image.at(1, 0) = GA64{{0.75, 0.5}};
  EXPECT_EQ(values_of<double>(npy_from_image(image, NpyType::float64)), (std::vector<double>{0, 0, 0.75, 0.5}));
  EXPECT_EQ(values_of<float>(npy_from_image(image, NpyType::float32)), (std::vector<float>{0, 0, 0.75f, 0.5f}));
  Image<RGBA8> bytes(1, 1);
  bytes.at(0, 0) = RGBA8{{0, 51, 255, 102}};
  EXPECT_EQ(values_of<double>(npy_from_image(bytes, NpyType::float64)), (std::vector<double>{0, 0.2, 1, 0.4}));
  EXPECT_THROW(npy_from_image(image, NpyType::uint8), std::invalid_argument);
  const NpyArray empty = npy_from_image(Image<RGBA32>(0, 4), NpyType::float32);
  EXPECT_EQ(empty.shape, (std::vector<std::int64_t>{4, 0, 4}));
  EXPECT_TRUE(empty.data.empty());
}

TEST(DefaultFormat, FollowsDtypeAndChannels) {
  const auto make = [](NpyType t, std::int64_t c) {
    NpyArray a;
    a.type = t;
    a.shape = {1, 1, c};
    return a;
  };
  EXPECT_EQ(default_format_for(make(NpyType::float64, 2), "a"), PixelFormat::ga64);
  EXPECT_EQ(default_format_for(make(NpyType::float32, 2), "a"), PixelFormat::ga32);
  EXPECT_EQ(default_format_for(make(NpyType::float32, 4), "a"), PixelFormat::rgba32);
  EXPECT_EQ(default_format_for(make(NpyType::float64, 4), "a"), PixelFormat::rgba32);
  EXPECT_EQ(default_format_for(make(NpyType::uint8, 4), "a"), PixelFormat::rgba8);
  EXPECT_EQ(error_of([&] { default_format_for(make(NpyType::float32, 3), "rgb.npy"); }),
            "rgb.npy: shape (1, 1, 3) is not an image of shape (height, width, 2), (height, width, 4) or (height, width, 5)");
  EXPECT_NE(error_of([&] { default_format_for(make(NpyType::uint8, 2), "u.npy"); }).find("u.npy: "),
            std::string::npos);
}

TEST(DisplayRgb, IntensityBecomesGrayOverTheBackground) {
  Image<GA64> image(3, 1);
  image.at(0, 0) = GA64{{0.5, 0.5}};
  image.at(1, 0) = GA64{{0.0, 0.0}};
  image.at(2, 0) = GA64{{1.0, 1.0}};
  EXPECT_EQ(display_rgb(image), (std::vector<std::uint8_t>{128, 128, 128, 0, 0, 0, 255, 255, 255}));
  EXPECT_EQ(display_rgb(image, {1.0, 1.0, 1.0}),
            (std::vector<std::uint8_t>{255, 255, 255, 255, 255, 255, 255, 255, 255}));
  EXPECT_EQ(display_rgb(image, {0.0, 0.2, 1.0}), (std::vector<std::uint8_t>{128, 153, 255, 0, 51, 255, 255, 255, 255}));
}

TEST(DisplayRgb, OverBlackRoundsEveryFloatAsLround) {
  // Every float near each rounding boundary (k + 1/2) / 255 and at the ends, against
  // lround(clamp(c) * 255) in double: the fast loop over black must give the same bytes.
  std::vector<float> values = {0.0f, -0.0f, 1.0f, 1.5f, -2.0f, std::nanf(""), std::numeric_limits<float>::infinity(),
                               std::numeric_limits<float>::denorm_min(), 1e-30f};
  for (int k = 0; k < 256; ++k) {
    float c = static_cast<float>((k + 0.5) / 255.0);
    for (int step = 0; step < 4; ++step) c = std::nextafter(c, 0.0f);
    for (int step = 0; step < 9; ++step, c = std::nextafter(c, 2.0f)) values.push_back(c);
  }
  Image<RGBA32> image(static_cast<std::int64_t>(values.size()), 1);
  for (std::size_t i = 0; i < values.size(); ++i) image.data()[i] = RGBA32{{values[i], values[i], values[i], 1.0f}};
  const std::vector<std::uint8_t> rgb = display_rgb(image);
  for (std::size_t i = 0; i < values.size(); ++i) {
    const double v = values[i] > 0 ? std::min(static_cast<double>(values[i]), 1.0) : 0.0;
    const auto expected = static_cast<std::uint8_t>(std::lround(v * 255.0));
    ASSERT_EQ(rgb[i * 3], expected) << "channel value " << values[i];
    ASSERT_EQ(rgb[i * 3 + 2], expected);
  }
}

TEST(DisplayRgb, PremultipliedColourOverTheBackgroundClamped) {
  Image<RGBA32> image(2, 1);
  image.at(0, 0) = RGBA32{{0.2f, 0.4f, 0.0f, 0.5f}};
  image.at(1, 0) = RGBA32{{2.0f, -1.0f, std::nanf(""), 1.5f}};
  EXPECT_EQ(display_rgb(image, {0.0, 0.0, 1.0}), (std::vector<std::uint8_t>{51, 102, 128, 255, 0, 0}));
  Image<RGBA8> bytes(1, 1);
  bytes.at(0, 0) = RGBA8{{51, 0, 0, 51}};
  EXPECT_EQ(display_rgb(bytes, {1.0, 1.0, 1.0}), (std::vector<std::uint8_t>{255, 204, 204}));
  Image<GA32> ga(1, 2);
  ga.at(0, 1) = GA32{{0.25f, 0.25f}};
  EXPECT_EQ(display_rgb(ga), (std::vector<std::uint8_t>{0, 0, 0, 64, 64, 64}));
}

TEST(DisplayRgb, IntoARowOfBytesGivesTheSameBytesAndRefusesAnotherSize) {
  Image<RGBA32> image(3, 2);
  image.at(1, 0) = RGBA32{{0.2f, 0.4f, 0.0f, 0.5f}};
  image.at(2, 1) = RGBA32{{1.0f, 0.5f, 0.25f, 1.0f}};
  const std::vector<std::uint8_t> whole = display_rgb(image, {0.0, 0.0, 1.0});
  // Row by row into one buffer, as render converts a frame's non-blank rectangle.
  std::vector<std::uint8_t> rows(whole.size(), 7);
  for (std::int64_t y = 0; y < 2; ++y)
    display_rgb_into(std::span<const RGBA32>(&image.at(0, y), 3), std::span(rows).subspan(static_cast<std::size_t>(y * 9), 9),
                     {0.0, 0.0, 1.0});
  EXPECT_EQ(rows, whole);
  std::vector<std::uint8_t> small(8);
  try {
    display_rgb_into(std::span<const RGBA32>(&image.at(0, 0), 3), std::span(small));
    ADD_FAILURE() << "an 8-byte buffer for 3 pixels was taken";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "display_rgb_into: 8 bytes for 3 pixels (3 bytes a pixel)");
  }
}

}  // namespace
}  // namespace sortlast
