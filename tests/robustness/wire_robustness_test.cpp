// Decoders against messages whose header promises more pixels than the region holds, and against
// every truncation and extension of valid messages: for every encoding, pixel format, wire
// format and region shape (plain and interleaved), each is refused with WireError and the image
// is left exactly as it was.
#include <gtest/gtest.h>

#include <cstring>

#include "sortlast/composite/wire_pixel.hpp"
#include "sortlast/encode/encoding.hpp"
#include "test_images.hpp"

namespace sortlast {
namespace {

constexpr std::int64_t kWidth = 24, kHeight = 10;

// Halves-style rectangles and interleaved regions of a 24 x 10 image.
const Region kRegions[] = {
    {{0, 0, 24, 10}, 0, 1}, {{0, 0, 12, 10}, 0, 1}, {{12, 5, 24, 10}, 0, 1}, {{0, 0, 24, 10}, 1, 2},
    {{0, 0, 24, 10}, 3, 4}, {{0, 0, 24, 10}, 6, 8}, {{3, 2, 17, 9}, 2, 5},
};
constexpr std::array<EncodingKind, kEncodingKindCount> kKinds = [] {
  std::array<EncodingKind, kEncodingKindCount> kinds{};
  for (std::size_t i = 0; i < kinds.size(); ++i) kinds[i] = kEncodingTraits[i].kind;
  return kinds;
}();

std::string describe(EncodingKind kind, const Region& r) {
  return std::string(encoding_name(kind)) + " region [" + std::to_string(r.rect.x0) + "," + std::to_string(r.rect.x1) +
         ")x[" + std::to_string(r.rect.y0) + "," + std::to_string(r.rect.y1) + ") phase " + std::to_string(r.phase) +
         " stride " + std::to_string(r.stride);
}

// Expects `message` to be refused for `region` with the image untouched.
template <class P, class W>
void expect_refused(EncodingKind kind, const Bytes& message, const Region& region, const std::string& what) {
  Image<P> image = testing::random_sparse_image<P>(kWidth, kHeight, 5);
  const Image<P> before = image;
  EXPECT_THROW(decode<W>(kind, message, image, region, Combine::incoming_in_front), WireError) << what;
  EXPECT_EQ(std::memcmp(image.data(), before.data(), image.pixels().size() * sizeof(P)), 0)
      << what << ": a refused message changed the image";
}

Bytes u16s(std::initializer_list<std::int64_t> values) {
  Bytes out;
  for (const std::int64_t v : values) put_u16(out, static_cast<std::uint16_t>(v));
  return out;
}

template <class P, class W>
void promises_more_than_the_region(EncodingKind kind, const Region& region) {
  const std::string what = describe(kind, region);
  const std::int64_t count = pixel_count(region, kWidth);
  const Rect& r = region.rect;
  const auto pixels = [](std::int64_t n) { return Bytes(static_cast<std::size_t>(n) * sizeof(W), std::byte{0x11}); };
  Bytes m;
  switch (kind) {
    case EncodingKind::full:  // one pixel more than the region holds
      expect_refused<P, W>(kind, pixels(count + 1), region, what + ": full +1 pixel");
      break;
    case EncodingKind::rect:
    case EncodingKind::adaptive:  // a rectangle one column wider than the region, with its pixels
      m = kind == EncodingKind::rect ? u16s({r.x0, r.y0, r.x1 + 1, r.y1}) : u16s({r.x1 + 1, r.y1, r.x0, r.y0});
      for (const std::byte b : pixels(count + r.height())) m.push_back(b);
      expect_refused<P, W>(kind, m, region, what + ": rectangle past the region");
      m = kind == EncodingKind::rect ? u16s({r.x0, r.y0, r.x1, r.y1}) : u16s({r.x1, r.y1, r.x0, r.y0});
      for (const std::byte b : pixels(count + 1)) m.push_back(b);
      expect_refused<P, W>(kind, m, region, what + ": rectangle +1 pixel");
      break;
    case EncodingKind::run_length:  // codes covering one pixel more, with every pixel
      m = u16s({0, count + 1});
      for (const std::byte b : pixels(count + 1)) m.push_back(b);
      expect_refused<P, W>(kind, m, region, what + ": runs +1 pixel");
      break;
    case EncodingKind::rect_run_length:
      m = u16s({r.x0, r.y0, r.x1, r.y1, 0, count + 1});
      for (const std::byte b : pixels(count + 1)) m.push_back(b);
      expect_refused<P, W>(kind, m, region, what + ": runs in the rectangle +1 pixel");
      m = u16s({r.x0, r.y0, r.x1, r.y1 + 1, 0, count});
      for (const std::byte b : pixels(count)) m.push_back(b);
      expect_refused<P, W>(kind, m, region, what + ": rectangle one row past the region");
      break;
    case EncodingKind::count: break;
  }
}

template <class P, class W>
void truncations_and_extensions(EncodingKind kind, const Region& region) {
  const std::string what = describe(kind, region);
  const Image<P> source = testing::random_sparse_image<P>(kWidth, kHeight, 17);
  Bytes message;
  encode<W>(kind, source, region, bounding_rect(source), message);
  {
    Image<P> image(kWidth, kHeight);
    EXPECT_NO_THROW(decode<W>(kind, message, image, region, Combine::replace)) << what;
  }
  for (std::size_t n = 0; n < message.size(); ++n)
    expect_refused<P, W>(kind, Bytes(message.begin(), message.begin() + static_cast<std::ptrdiff_t>(n)), region,
                         what + ": cut to " + std::to_string(n) + " of " + std::to_string(message.size()) + " bytes");
  for (std::size_t extra = 1; extra <= sizeof(W) + 2; ++extra) {
    Bytes longer = message;
    longer.resize(message.size() + extra, std::byte{0x42});
    expect_refused<P, W>(kind, longer, region, what + ": " + std::to_string(extra) + " bytes too many");
  }
}

template <class P>
void every_case() {
  for (const WireFormat wire : {WireFormat::native, WireFormat::half, WireFormat::rgba8}) {
    if (wire == WireFormat::half && std::is_same_v<typename P::channel_type, std::uint8_t>) continue;
    visit_wire<P>(wire, [](auto w) {
      using W = decltype(w);
      for (const EncodingKind kind : kKinds)
        for (const Region& region : kRegions) {
          promises_more_than_the_region<P, W>(kind, region);
          truncations_and_extensions<P, W>(kind, region);
        }
    });
  }
}

TEST(WireRobustness, Ga64) { every_case<GA64>(); }
TEST(WireRobustness, Rgba32) { every_case<RGBA32>(); }
TEST(WireRobustness, Ga32) { every_case<GA32>(); }
TEST(WireRobustness, Rgba8) { every_case<RGBA8>(); }

}  // namespace
}  // namespace sortlast
