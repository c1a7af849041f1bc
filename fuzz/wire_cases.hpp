// The layout of a wire fuzz input, shared by the fuzz target and the seed generator:
//
//   byte 0: bits 0-2 encoding (modulo the number of encodings), bits 3-4 pixel format, bits 5-6 wire format (modulo 3),
//           bit 7 set for the round-trip mode (the rest is an image to encode, not a message)
//   byte 1: bits 0-1 combine mode, bits 2-7 region case (modulo the number of cases); combine
//           mode 3 chooses the depth format rgbaz32 instead, whose wire is always native: then
//           byte 0's format bits choose the combine mode (modulo 3) and its wire bits are unused
//   byte 2..: the message the decoder is promised to fit the region
#pragma once

#include <array>
#include <cstdint>

#include "sortlast/composite/method.hpp"
#include "sortlast/encode/wire.hpp"
#include "sortlast/image/pixel.hpp"
#include "sortlast/image/region.hpp"

namespace sortlast::fuzz {

// An image size and the region of it that a message is promised to carry.
struct RegionCase {
  std::int64_t width, height;
  Region region;
};

// Plain rectangles as the halves schedule makes them, interleaved regions (stride > 1) as the
// interleaved schedule makes them, and odd ones: a single pixel, no pixels, a stride that does not
// divide the width, a stride larger than the image, one region of more than 65535 pixels so
// that run lengths are split, and (last, so that older inputs keep their case) images with a
// side above 65535, whose rectangle headers have 32-bit fields.
inline constexpr std::array<RegionCase, 18> kRegionCases{{
    {16, 8, {{0, 0, 16, 8}, 0, 1}},
    {16, 8, {{0, 0, 8, 8}, 0, 1}},
    {16, 8, {{8, 4, 16, 8}, 0, 1}},
    {16, 8, {{3, 2, 4, 3}, 0, 1}},
    {16, 8, {{5, 5, 5, 7}, 0, 1}},
    {16, 8, {{0, 0, 16, 8}, 0, 2}},
    {16, 8, {{0, 0, 16, 8}, 1, 2}},
    {16, 8, {{0, 0, 16, 8}, 3, 4}},
    {16, 8, {{0, 0, 16, 8}, 5, 8}},
    {17, 9, {{0, 0, 17, 9}, 2, 3}},
    {17, 9, {{2, 1, 13, 7}, 4, 5}},
    {7, 5, {{0, 0, 7, 5}, 100, 256}},
    {1, 1, {{0, 0, 1, 1}, 0, 1}},
    {1, 40, {{0, 0, 1, 40}, 0, 1}},
    {40, 1, {{0, 0, 40, 1}, 6, 7}},
    {260, 256, {{0, 0, 260, 256}, 0, 1}},
    {70000, 1, {{65530, 0, 70000, 1}, 0, 1}},
    {1, 70000, {{0, 0, 1, 70000}, 1, 3}},
}};

inline constexpr std::array<EncodingKind, kEncodingKindCount> kEncodings = [] {
  std::array<EncodingKind, kEncodingKindCount> kinds{};
  for (std::size_t i = 0; i < kinds.size(); ++i) kinds[i] = kEncodingTraits[i].kind;
  return kinds;
}();
inline constexpr PixelFormat kFormats[] = {PixelFormat::ga64, PixelFormat::rgba32, PixelFormat::ga32,
                                           PixelFormat::rgba8};
inline constexpr WireFormat kWires[] = {WireFormat::native, WireFormat::half, WireFormat::rgba8};
inline constexpr Combine kCombines[] = {Combine::incoming_in_front, Combine::incoming_behind, Combine::replace};
inline constexpr std::uint8_t kRoundTripBit = 0x80;

// What the first two bytes of an input choose.
struct WireChoice {
  EncodingKind encoding;
  PixelFormat format;
  WireFormat wire;
  Combine combine;
  const RegionCase* region;
  bool round_trip;
};

inline WireChoice parse_choice(std::uint8_t b0, std::uint8_t b1) {
  const bool depth = (b1 & 3) == 3;
  return {kEncodings[(b0 & 7) % kEncodings.size()],
          depth ? PixelFormat::rgbaz32 : kFormats[(b0 >> 3) & 3],
          depth ? WireFormat::native : kWires[((b0 >> 5) & 3) % 3],
          kCombines[(depth ? (b0 >> 3) & 3 : b1 & 3) % 3],
          &kRegionCases[static_cast<std::size_t>(b1 >> 2) % kRegionCases.size()],
          (b0 & kRoundTripBit) != 0};
}

// The first two bytes of an input for these choices (indices into the tables above).
inline std::array<std::uint8_t, 2> choice_bytes(int encoding, int format, int wire, int combine, int region,
                                                bool round_trip) {
  return {static_cast<std::uint8_t>(encoding | (format << 3) | (wire << 5) | (round_trip ? kRoundTripBit : 0)),
          static_cast<std::uint8_t>(combine | (region << 2))};
}

// The same for the depth format rgbaz32 (native wire).
inline std::array<std::uint8_t, 2> depth_choice_bytes(int encoding, int combine, int region, bool round_trip) {
  return {static_cast<std::uint8_t>(encoding | (combine << 3) | (round_trip ? kRoundTripBit : 0)),
          static_cast<std::uint8_t>(3 | (region << 2))};
}

}  // namespace sortlast::fuzz
