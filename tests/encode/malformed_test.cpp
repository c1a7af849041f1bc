// Decoders refuse every message that does not fit the region they were promised.
#include <gtest/gtest.h>

#include "sortlast/encode/encoding.hpp"
#include "test_images.hpp"

namespace sortlast {
namespace {

Bytes u16s(std::initializer_list<int> values) {
  Bytes out;
  for (int v : values) put_u16(out, static_cast<std::uint16_t>(v));
  return out;
}

Bytes with_pixels(Bytes head, std::size_t pixels) {
  head.resize(head.size() + pixels * sizeof(GA64), std::byte{0x3f});
  return head;
}

void expect_refused(EncodingKind kind, const Bytes& message, const Region& region, const std::string& words,
                    std::int64_t width = 16, std::int64_t height = 8) {
  Image<GA64> image(width, height);
  const Image<GA64> before = image;
  try {
    decode(kind, message, image, region, Combine::incoming_in_front);
    FAIL() << encoding_name(kind) << ": accepted a malformed message (" << words << ")";
  } catch (const WireError& e) {
    EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
  }
}

const Region kLeftHalf{{0, 0, 8, 8}, 0, 1};  // 64 pixels

TEST(Malformed, FullWithWrongLength) {
  expect_refused(EncodingKind::full, with_pixels({}, 63), kLeftHalf, "region of 64 pixels");
  expect_refused(EncodingKind::full, with_pixels({}, 65), kLeftHalf, "region of 64 pixels");
  expect_refused(EncodingKind::full, Bytes(64 * 16 + 1), kLeftHalf, "region of 64 pixels");
}

TEST(Malformed, RectHeaderTooShort) {
  expect_refused(EncodingKind::rect, u16s({0, 0, 1}), kLeftHalf, "shorter than the 8-byte rectangle header");
  expect_refused(EncodingKind::rect_run_length, Bytes{}, kLeftHalf, "shorter than the 8-byte");
}

// An image wider than 65535 has 32-bit rectangle fields: a 16-bit header is too short, and a
// field past the image is refused.
TEST(Malformed, WideRectHeader) {
  const Region row{{0, 0, 70000, 1}, 0, 1};
  for (EncodingKind kind : {EncodingKind::rect, EncodingKind::rect_run_length, EncodingKind::adaptive}) {
    expect_refused(kind, u16s({0, 0, 1, 1}), row, "shorter than the 16-byte rectangle header", 70000, 1);
    expect_refused(kind, with_pixels(u16s({0, 0, 0, 0, 70001 - 65536, 1, 1, 0}), 70001), row, "is not a non-empty part",
                   70000, 1);
  }
  expect_refused(EncodingKind::rect, with_pixels(u16s({69990 - 65536, 1, 0, 0, 69992 - 65536, 1, 1, 0}), 3), row,
                 "holds 2 pixels", 70000, 1);
}

TEST(Malformed, RectOutsideTheRegion) {
  for (EncodingKind kind : {EncodingKind::rect, EncodingKind::rect_run_length}) {
    expect_refused(kind, with_pixels(u16s({4, 0, 9, 1}), 5), kLeftHalf, "is not a non-empty part of the region");
    expect_refused(kind, with_pixels(u16s({0, 7, 1, 9}), 2), kLeftHalf, "is not a non-empty part");
    expect_refused(kind, with_pixels(u16s({65535, 65535, 65535, 65535}), 0), kLeftHalf, "is not a non-empty part");
    expect_refused(kind, u16s({5, 2, 3, 4}), kLeftHalf, "is not a non-empty part");  // x1 < x0
    expect_refused(kind, u16s({3, 2, 3, 4}), kLeftHalf, "is not a non-empty part");  // empty but not zero
  }
}

TEST(Malformed, RectPixelCountMismatch) {
  // A 2 x 2 rectangle promises 4 pixels.
  expect_refused(EncodingKind::rect, with_pixels(u16s({1, 1, 3, 3}), 3), kLeftHalf, "holds 4 pixels");
  expect_refused(EncodingKind::rect, with_pixels(u16s({1, 1, 3, 3}), 5), kLeftHalf, "holds 4 pixels");
  expect_refused(EncodingKind::rect, with_pixels(u16s({0, 0, 0, 0}), 1), kLeftHalf, "holds 0 pixels");
}

TEST(Malformed, RunLengthsShortOrLong) {
  // 64 pixels: codes covering 63, codes covering 65, codes cut in the middle of a field.
  expect_refused(EncodingKind::run_length, u16s({60, 3}), kLeftHalf, "end after 63 of 64");
  expect_refused(EncodingKind::run_length, with_pixels(u16s({60, 5}), 5), kLeftHalf, "cover 65 pixels");
  Bytes cut = u16s({60});
  cut.push_back(std::byte{4});
  expect_refused(EncodingKind::run_length, cut, kLeftHalf, "end after 60 of 64");
  expect_refused(EncodingKind::run_length, Bytes{}, kLeftHalf, "end after 0 of 64");
}

TEST(Malformed, RunLengthPixelBytesMismatch) {
  expect_refused(EncodingKind::run_length, with_pixels(u16s({60, 4}), 3), kLeftHalf, "promise 4 non-blank pixels");
  expect_refused(EncodingKind::run_length, with_pixels(u16s({60, 4}), 5), kLeftHalf, "promise 4 non-blank pixels");
  Bytes odd = with_pixels(u16s({0, 64}), 64);
  odd.pop_back();
  expect_refused(EncodingKind::run_length, odd, kLeftHalf, "promise 64 non-blank pixels");
}

TEST(Malformed, RectRunLengthInsideTheRectangle) {
  // A 2 x 2 rectangle: runs must cover 4 pixels; an empty rectangle carries nothing more.
  expect_refused(EncodingKind::rect_run_length, u16s({1, 1, 3, 3, 0, 3}), kLeftHalf, "end after 3 of 4");
  expect_refused(EncodingKind::rect_run_length, with_pixels(u16s({1, 1, 3, 3, 0, 5}), 5), kLeftHalf, "cover 5 pixels");
  expect_refused(EncodingKind::rect_run_length, u16s({0, 0, 0, 0, 0}), kLeftHalf, "promise 0 non-blank pixels");
}

TEST(Malformed, AdaptiveHeaders) {
  // Corners swapped on one axis only are neither a brc nor a br header.
  expect_refused(EncodingKind::adaptive, u16s({3, 1, 1, 3}), kLeftHalf, "is not a non-empty part");
  // A br body (corners swapped) must carry every pixel of its rectangle.
  expect_refused(EncodingKind::adaptive, with_pixels(u16s({3, 3, 1, 1}), 3), kLeftHalf, "holds 4 pixels");
  expect_refused(EncodingKind::adaptive, with_pixels(u16s({9, 3, 1, 1}), 16), kLeftHalf, "is not a non-empty part");
  // A brc body must have run lengths covering the rectangle.
  expect_refused(EncodingKind::adaptive, u16s({1, 1, 3, 3, 0, 3}), kLeftHalf, "end after 3 of 4");
}

TEST(Malformed, InterleavedRegionCounts) {
  const Region odd{{0, 0, 16, 8}, 1, 2};  // 64 of the 128 pixels
  expect_refused(EncodingKind::full, with_pixels({}, 128), odd, "region of 64 pixels");
  expect_refused(EncodingKind::run_length, with_pixels(u16s({100, 28}), 28), odd, "cover 100 pixels but the region holds 64");
}

TEST(Malformed, NothingOutsideTheRegionIsTouchedByValidMessages) {
  Image<GA64> image(16, 8);
  Bytes message = with_pixels(u16s({0, 64}), 64);
  decode(EncodingKind::run_length, message, image, kLeftHalf, Combine::incoming_in_front);
  for (std::int64_t y = 0; y < 8; ++y)
    for (std::int64_t x = 8; x < 16; ++x) EXPECT_TRUE(is_blank(image.at(x, y)));
}

}  // namespace
}  // namespace sortlast
