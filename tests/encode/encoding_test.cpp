// Round trips: encoding a region then decoding it into a blank image reproduces exactly the
// region's pixels and touches nothing else, for every encoding, pixel format and pattern.
#include <gtest/gtest.h>

#include <functional>

#include "sortlast/encode/encoding.hpp"
#include "test_images.hpp"

namespace sortlast {
namespace {

using sortlast::testing::make_pixel;

// Every encoding, from the table that defines them.
constexpr std::array<EncodingKind, kEncodingKindCount> kAll = [] {
  std::array<EncodingKind, kEncodingKindCount> kinds{};
  for (std::size_t i = 0; i < kinds.size(); ++i) kinds[i] = kEncodingTraits[i].kind;
  return kinds;
}();

template <class P>
using Pattern = std::function<bool(std::int64_t x, std::int64_t y, std::int64_t width)>;

template <class P>
Image<P> make_image(std::int64_t w, std::int64_t h, const Pattern<P>& nonblank) {
  Image<P> image(w, h);
  for (std::int64_t y = 0; y < h; ++y)
    for (std::int64_t x = 0; x < w; ++x)
      if (nonblank(x, y, w)) image.at(x, y) = make_pixel<P>(0.25 + 0.5 * static_cast<double>((x * 7 + y * 3) % 11) / 11.0, 0.5);
  return image;
}

// Encodes `region` of `image` and decodes it into a blank image: the region must come back exact,
// everything else must stay blank, and the received bounds must hold every non-blank pixel.
template <class P>
void round_trip(const Image<P>& image, const Region& region, EncodingKind kind, std::size_t* size = nullptr) {
  const Rect bounds = bounding_rect(image, region.rect);
  Bytes message;
  encode(kind, image, region, bounds, message);
  if (size) *size = message.size();
  Image<P> out(image.width(), image.height());
  const Decoded d = decode(kind, message, out, region, Combine::incoming_in_front);
  for (std::int64_t y = 0; y < image.height(); ++y)
    for (std::int64_t x = 0; x < image.width(); ++x) {
      const bool inside = region.rect.contains(Rect{x, y, x + 1, y + 1}) &&
                          (y * image.width() + x) % region.stride == region.phase;
      const P want = inside ? image.at(x, y) : P{};
      ASSERT_EQ(out.at(x, y), want) << encoding_name(kind) << " at " << x << "," << y;
      if (inside && !is_blank(want)) {
        ASSERT_TRUE(d.bounds.contains(Rect{x, y, x + 1, y + 1}));
      }
    }
}

template <class P>
void round_trip_all(const Image<P>& image) {
  const std::int64_t w = image.width(), h = image.height();
  const Region regions[] = {
      whole_image(w, h),
      {{w / 3, h / 4, w - w / 5, h}, 0, 1},
      {{0, 0, w, h}, 1 % 2, 2},
      {{0, 0, w, h}, 5 % 8, 8},
      {{0, 0, w, h}, 0, 64},
  };
  for (const Region& region : regions)
    for (EncodingKind kind : kAll) round_trip(image, region, kind);
}

template <class P>
class EncodingRoundTrip : public ::testing::Test {};
using Formats = ::testing::Types<GA64, RGBA32, GA32, RGBA8>;
TYPED_TEST_SUITE(EncodingRoundTrip, Formats);

TYPED_TEST(EncodingRoundTrip, AllBlank) {
  round_trip_all(make_image<TypeParam>(37, 21, [](auto, auto, auto) { return false; }));
}

TYPED_TEST(EncodingRoundTrip, AllNonBlank) {
  round_trip_all(make_image<TypeParam>(37, 21, [](auto, auto, auto) { return true; }));
}

TYPED_TEST(EncodingRoundTrip, Alternating) {
  round_trip_all(make_image<TypeParam>(37, 21, [](auto x, auto y, auto w) { return (y * w + x) % 2 == 0; }));
}

TYPED_TEST(EncodingRoundTrip, SinglePixel) {
  round_trip_all(make_image<TypeParam>(37, 21, [](auto x, auto y, auto) { return x == 30 && y == 17; }));
  round_trip_all(make_image<TypeParam>(37, 21, [](auto x, auto y, auto) { return x == 0 && y == 0; }));
}

TYPED_TEST(EncodingRoundTrip, OnePixelImage) {
  round_trip_all(make_image<TypeParam>(1, 1, [](auto, auto, auto) { return true; }));
  round_trip_all(make_image<TypeParam>(1, 1, [](auto, auto, auto) { return false; }));
}

TYPED_TEST(EncodingRoundTrip, OddSizeRandomImage) {
  round_trip_all(sortlast::testing::random_sparse_image<TypeParam>(769, 383, 7));
}

// 300 x 300 = 90000 pixels: blank and non-blank runs longer than 65535 must be split.
TYPED_TEST(EncodingRoundTrip, RunsLongerThan65535) {
  round_trip_all(make_image<TypeParam>(300, 300, [](auto, auto y, auto) { return y >= 230; }));
  round_trip_all(make_image<TypeParam>(300, 300, [](auto, auto y, auto) { return y < 225; }));
  round_trip_all(make_image<TypeParam>(300, 300, [](auto, auto, auto) { return true; }));
}

// Sides above 65535: the rectangle header widens, runs longer than 65535 in one row are split,
// and every encoding round-trips (runs and rectangles starting past 65535 included).
TYPED_TEST(EncodingRoundTrip, SidesAbove65535) {
  round_trip_all(make_image<TypeParam>(70000, 1, [](auto x, auto, auto) { return x % 997 < 3 || (x > 66000 && x < 69000); }));
  round_trip_all(make_image<TypeParam>(1, 70000, [](auto, auto y, auto) { return y > 68000 || y == 5; }));
  round_trip_all(make_image<TypeParam>(70001, 2, [](auto x, auto y, auto) { return y == 1 && x > 65600; }));
}

TEST(RectHeader, FieldsWidenOnlyWhenASideExceeds65535) {
  EXPECT_EQ(rect_field_bytes(65535, 65535), 2u);
  EXPECT_EQ(rect_field_bytes(65536, 1), 4u);
  EXPECT_EQ(rect_field_bytes(1, 70000), 4u);
  EXPECT_EQ(rect_field_bytes(0xffffffffLL, 1), 4u);
  EXPECT_EQ(rect_field_bytes(1, 0x100000000LL), 8u);

  Image<GA32> wide(70000, 1);
  wide.at(69990, 0) = GA32{{0.5f, 0.5f}};
  Bytes message;
  RectEncoding::encode<GA32>(wide, whole_image(70000, 1), Rect{69990, 0, 69991, 1}, message);
  ASSERT_EQ(message.size(), 16 + sizeof(GA32));
  const auto u32 = [&](std::size_t at) { return std::uint32_t{get_u16(&message[at])} | std::uint32_t{get_u16(&message[at + 2])} << 16; };
  EXPECT_EQ(u32(0), 69990u);
  EXPECT_EQ(u32(4), 0u);
  EXPECT_EQ(u32(8), 69991u);
  EXPECT_EQ(u32(12), 1u);

  Image<GA32> narrow(65535, 1);
  message.clear();
  RectEncoding::encode<GA32>(narrow, whole_image(65535, 1), Rect{65534, 0, 65535, 1}, message);
  ASSERT_EQ(message.size(), 8 + sizeof(GA32));
  EXPECT_EQ(get_u16(&message[0]), 65534);
  EXPECT_EQ(get_u16(&message[4]), 65535);
}

TEST(RunLength, LongRunsAreSplitWithZeroLengthRuns) {
  // 70000 blank pixels then 2 non-blank: codes 65535, 0, 4465, 2.
  Image<GA32> image(70002, 1);
  image.at(70000, 0) = GA32{{0.5f, 0.5f}};
  image.at(70001, 0) = GA32{{0.5f, 0.5f}};
  Bytes message;
  RunLengthEncoding::encode<GA32>(image, whole_image(70002, 1), message);
  ASSERT_EQ(message.size(), 4 * 2 + 2 * sizeof(GA32));
  EXPECT_EQ(get_u16(&message[0]), 65535);
  EXPECT_EQ(get_u16(&message[2]), 0);
  EXPECT_EQ(get_u16(&message[4]), 4465);
  EXPECT_EQ(get_u16(&message[6]), 2);
}

TEST(RunLength, StartsWithABlankRunEvenWhenEmpty) {
  Image<GA64> image(4, 1);
  image.at(0, 0) = GA64{{0.5, 0.5}};
  Bytes message;
  RunLengthEncoding::encode<GA64>(image, whole_image(4, 1), message);
  ASSERT_EQ(message.size(), 3 * 2 + sizeof(GA64));
  EXPECT_EQ(get_u16(&message[0]), 0);
  EXPECT_EQ(get_u16(&message[2]), 1);
  EXPECT_EQ(get_u16(&message[4]), 3);
}

TEST(MessageSizes, FollowTheWireFormat) {
  auto image = make_image<GA64>(40, 30, [](auto x, auto y, auto) { return x >= 10 && x < 20 && y >= 5 && y < 8; });
  const Region region = whole_image(40, 30);
  std::size_t full = 0, rect = 0, rle = 0, brc = 0;
  round_trip(image, region, EncodingKind::full, &full);
  round_trip(image, region, EncodingKind::rect, &rect);
  round_trip(image, region, EncodingKind::run_length, &rle);
  round_trip(image, region, EncodingKind::rect_run_length, &brc);
  EXPECT_EQ(full, 40u * 30u * 16u);
  EXPECT_EQ(rect, 8u + 10u * 3u * 16u);
  // Rows 5..7 hold a run of 10 each: codes blank, 10, blank, 10, blank, 10, blank.
  EXPECT_EQ(rle, 7u * 2u + 30u * 16u);
  // Inside the 10 x 3 rectangle everything is non-blank: codes 0, 30.
  EXPECT_EQ(brc, 8u + 2u * 2u + 30u * 16u);
}

TEST(Adaptive, PicksTheSmallerOfRectangleAndRectangleRunLength) {
  // Dense rectangle: br wins; sparse rectangle: brc wins. Either way no longer than both.
  auto dense = make_image<GA64>(40, 30, [](auto x, auto y, auto) { return x >= 10 && x < 20 && y >= 5 && y < 8; });
  auto sparse = make_image<GA64>(40, 30, [](auto x, auto y, auto) { return (x == 3 && y == 2) || (x == 30 && y == 25); });
  auto stripes = make_image<GA64>(40, 30, [](auto x, auto, auto) { return x % 2 == 0; });
  for (const Image<GA64>* image : {&dense, &sparse, &stripes}) {
    const Region region = whole_image(40, 30);
    std::size_t br = 0, brc = 0, adaptive = 0;
    round_trip(*image, region, EncodingKind::rect, &br);
    round_trip(*image, region, EncodingKind::rect_run_length, &brc);
    round_trip(*image, region, EncodingKind::adaptive, &adaptive);
    EXPECT_EQ(adaptive, std::min(br, brc));
  }
}

TEST(WirePixels, HalfAndEightBitRoundTripWithinTheirPrecision) {
  const Image<RGBA32> image = sortlast::testing::random_sparse_image<RGBA32>(53, 29, 11);
  for (EncodingKind kind : kAll) {
    Bytes half, bytes8;
    encode<Pixel<Half, 4>>(kind, image, whole_image(53, 29), bounding_rect(image), half);
    encode<Pixel<std::uint8_t, 4>>(kind, image, whole_image(53, 29), bounding_rect(image), bytes8);
    Image<RGBA32> from_half(53, 29), from_bytes8(53, 29);
    decode<Pixel<Half, 4>>(kind, half, from_half, whole_image(53, 29), Combine::incoming_in_front);
    decode<Pixel<std::uint8_t, 4>>(kind, bytes8, from_bytes8, whole_image(53, 29), Combine::incoming_in_front);
    EXPECT_LE(sortlast::testing::max_difference(from_half, image), std::ldexp(1.0, -11)) << encoding_name(kind);
    EXPECT_LE(sortlast::testing::max_difference(from_bytes8, image), 0.5 / 255 + 1e-7) << encoding_name(kind);
  }
}

TEST(WirePixels, HalfConversion) {
  for (float v : {0.0f, 1.0f, -2.5f, 0.333251953125f, 65504.0f, 6.103515625e-05f, 5.9604644775390625e-08f})
    EXPECT_EQ(float_from_half(half_from_float(v)), v) << v;
  EXPECT_EQ(half_from_float(1.0f).bits, 0x3c00);
  EXPECT_EQ(half_from_float(65520.0f).bits, 0x7c00);            // rounds past the largest half
  EXPECT_EQ(half_from_float(1.0f + 1.0f / 2048).bits, 0x3c00);  // halfway: to even
  EXPECT_EQ(half_from_float(1.0f + 3.0f / 2048).bits, 0x3c02);  // halfway: to even, upwards
  EXPECT_TRUE(std::isnan(float_from_half(half_from_float(NAN))));
  EXPECT_NEAR(float_from_half(half_from_float(0.1f)), 0.1f, 0.1f * std::ldexp(1.0f, -11));
}

TEST(CombineModes, FrontAndBackFollowOver) {
  Image<GA64> local(2, 1), sender(2, 1);
  local.at(0, 0) = GA64{{0.2, 0.5}};
  sender.at(0, 0) = GA64{{0.4, 0.6}};
  sender.at(1, 0) = GA64{{0.1, 0.1}};
  for (EncodingKind kind : kAll) {
    Bytes message;
    encode(kind, sender, whole_image(2, 1), bounding_rect(sender), message);
    Image<GA64> front = local, behind = local;
    decode(kind, message, front, whole_image(2, 1), Combine::incoming_in_front);
    decode(kind, message, behind, whole_image(2, 1), Combine::incoming_behind);
    EXPECT_EQ(front.at(0, 0), over(sender.at(0, 0), local.at(0, 0)));
    EXPECT_EQ(behind.at(0, 0), over(local.at(0, 0), sender.at(0, 0)));
    EXPECT_EQ(front.at(1, 0), sender.at(1, 0));
  }
}

}  // namespace
}  // namespace sortlast
