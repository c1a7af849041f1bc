// Depth pixels through every encoding: blank means opacity 0 or background depth, so the sparse
// encodings skip exactly those pixels; decoding combines with the depth operator, the incoming
// pixel winning ties when it is in front; narrow wire formats are refused.
#include <gtest/gtest.h>

#include "depth_images.hpp"
#include "sortlast/composite/wire_pixel.hpp"
#include "sortlast/encode/encoding.hpp"

namespace sortlast {
namespace {

using sortlast::testing::random_depth_image;

constexpr EncodingKind kAll[] = {EncodingKind::full, EncodingKind::rect, EncodingKind::run_length,
                                 EncodingKind::rect_run_length, EncodingKind::adaptive};

Image<RGBAZ32> canonical(Image<RGBAZ32> image) {
  clear_blank_pixels(image.data(), image.pixel_count());
  return image;
}

TEST(DepthEncoding, RoundTripsSkipBlankPixels) {
  const Image<RGBAZ32> image = canonical(random_depth_image(53, 41, 7));
  const Region region{Rect{3, 2, 50, 39}};
  const std::int64_t nonblank = count_nonblank(image, region.rect);
  const Rect bounds = bounding_rect(image, region.rect);
  ASSERT_GT(nonblank, 100);
  for (EncodingKind kind : kAll) {
    Bytes message;
    encode(kind, image, region, bounds, message);
    Image<RGBAZ32> out(image.width(), image.height());
    const Decoded d = decode(kind, message, out, region, Combine::incoming_in_front);
    for (std::int64_t y = 0; y < image.height(); ++y)
      for (std::int64_t x = 0; x < image.width(); ++x) {
        const bool inside = x >= region.rect.x0 && x < region.rect.x1 && y >= region.rect.y0 && y < region.rect.y1;
        const RGBAZ32 want = inside ? image.at(x, y) : RGBAZ32{};
        ASSERT_EQ(out.at(x, y), want) << encoding_name(kind) << " at " << x << "," << y;
      }
    EXPECT_TRUE(d.bounds.contains(bounds)) << encoding_name(kind);
    if (kind == EncodingKind::full) {
      EXPECT_EQ(message.size(), static_cast<std::size_t>(region.rect.area()) * 20);
    }
    if (kind == EncodingKind::rect) {
      EXPECT_EQ(message.size(), 8 + static_cast<std::size_t>(bounds.area()) * 20);
    }
    if (kind == EncodingKind::run_length) {
      // Every code is 2 bytes; the rest are the non-blank pixels, 20 bytes each.
      EXPECT_EQ((message.size() - static_cast<std::size_t>(nonblank) * 20) % 2, 0u);
      EXPECT_EQ(d.pixels, nonblank);
    }
  }
}

TEST(DepthEncoding, DecodingKeepsTheNearerPixelAndBreaksTiesByPosition) {
  const float inf = std::numeric_limits<float>::infinity();
  Image<RGBAZ32> incoming(4, 1), mine(4, 1);
  incoming.at(0, 0) = {{0.1f, 0.0f, 0.0f, 1.0f, 1.0f}};  // nearer than mine
  mine.at(0, 0) = {{0.0f, 0.2f, 0.0f, 1.0f, 2.0f}};
  incoming.at(1, 0) = {{0.1f, 0.0f, 0.0f, 1.0f, 3.0f}};  // farther than mine
  mine.at(1, 0) = {{0.0f, 0.2f, 0.0f, 1.0f, 2.0f}};
  incoming.at(2, 0) = {{0.1f, 0.0f, 0.0f, 1.0f, 2.0f}};  // a tie
  mine.at(2, 0) = {{0.0f, 0.2f, 0.0f, 1.0f, 2.0f}};
  incoming.at(3, 0) = {{0.1f, 0.0f, 0.0f, 1.0f, inf}};   // blank: never wins
  mine.at(3, 0) = {{0.0f, 0.2f, 0.0f, 1.0f, 1e30f}};
  const Region region{incoming.bounds()};
  for (EncodingKind kind : kAll) {
    Bytes message;
    encode(kind, incoming, region, incoming.bounds(), message);
    for (Combine mode : {Combine::incoming_in_front, Combine::incoming_behind}) {
      Image<RGBAZ32> out = mine;
      decode(kind, message, out, region, mode);
      EXPECT_EQ(out.at(0, 0), incoming.at(0, 0)) << encoding_name(kind);
      EXPECT_EQ(out.at(1, 0), mine.at(1, 0)) << encoding_name(kind);
      EXPECT_EQ(out.at(2, 0), mode == Combine::incoming_in_front ? incoming.at(2, 0) : mine.at(2, 0)) << encoding_name(kind);
      EXPECT_EQ(out.at(3, 0), mine.at(3, 0)) << encoding_name(kind);
    }
  }
}

// The decoders' length checks count depth pixels as 20 bytes.
TEST(DepthEncoding, MalformedMessagesAreRefused) {
  Image<RGBAZ32> image(8, 4);
  const Region region{image.bounds()};
  Bytes short_full(32 * 20 - 4);
  EXPECT_THROW(decode(EncodingKind::full, short_full, image, region, Combine::incoming_in_front), WireError);
  try {
    decode(EncodingKind::full, Bytes(16 * 32), image, region, Combine::incoming_in_front);
    ADD_FAILURE() << "a message of 16-byte pixels accepted";
  } catch (const WireError& e) {
    EXPECT_STREQ(e.what(), "full message of 512 bytes for a region of 32 pixels of 20 bytes");
  }
  Bytes runs;
  put_u16(runs, 30);
  put_u16(runs, 2);
  runs.resize(runs.size() + 2 * 20 - 1);  // one byte short of two pixels
  EXPECT_THROW(decode(EncodingKind::run_length, runs, image, region, Combine::incoming_behind), WireError);
  EXPECT_EQ(count_nonblank(image), 0);
}

TEST(DepthEncoding, NarrowWireFormatsAreRefused) {
  for (WireFormat wire : {WireFormat::half, WireFormat::rgba8}) {
    try {
      visit_wire<RGBAZ32>(wire, [](auto) {});
      ADD_FAILURE() << "wire format " << wire_format_name(wire) << " accepted for rgbaz32";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("would round the depth of rgbaz32 pixels"), std::string::npos) << e.what();
    }
  }
  bool native = false;
  visit_wire<RGBAZ32>(WireFormat::native, [&](auto w) { native = std::is_same_v<decltype(w), RGBAZ32>; });
  EXPECT_TRUE(native);
}

}  // namespace
}  // namespace sortlast
