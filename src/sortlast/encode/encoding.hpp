// One entry point over the encodings, chosen at run time by EncodingKind, for pixels of type P
// travelling as wire pixels W (W = P unless a compact wire format was asked for).
#pragma once

#include "sortlast/encode/auto_encoding.hpp"
#include "sortlast/encode/encoding_kind.hpp"
#include "sortlast/encode/full_encoding.hpp"
#include "sortlast/encode/rect_encoding.hpp"
#include "sortlast/encode/rect_run_length_encoding.hpp"
#include "sortlast/encode/run_length_encoding.hpp"

namespace sortlast {

// W = void stands for the image's own pixel type on the wire.
template <class W, class P>
using WireOf = std::conditional_t<std::is_void_v<W>, P, W>;

// Appends to `out` the message carrying the pixels of `region` of `image`. `bounds` must hold
// every non-blank pixel of the region; only the rectangle encodings look at it.
template <class W = void, class Img>
void encode(EncodingKind kind, const Img& image, const Region& region, const Rect& bounds, Bytes& out) {
  using V = WireOf<W, typename Img::pixel_type>;
  switch (kind) {
    case EncodingKind::full: return FullEncoding::encode<V>(image, region, out);
    case EncodingKind::rect: return RectEncoding::encode<V>(image, region, bounds, out);
    case EncodingKind::run_length: return RunLengthEncoding::encode<V>(image, region, out);
    case EncodingKind::rect_run_length: return RectRunLengthEncoding::encode<V>(image, region, bounds, out);
    case EncodingKind::adaptive: return AutoEncoding::encode<V>(image, region, bounds, out);
    case EncodingKind::count: break;
  }
  throw std::invalid_argument("encode: not an encoding kind");
}

struct Decoded {
  Rect bounds;              // a rectangle holding every non-blank pixel received
  std::int64_t pixels = 0;  // pixels combined into the image
};

// Decodes a message promised to carry `region` and combines it into `image`. Throws WireError
// for a malformed message; never touches pixels outside the region. With `base` (a buffer of
// the image's size, not null), the message is combined with base's pixels instead of the
// image's own, which are overwritten where the message reaches (combine_span_from; the full and
// run-length encodings reach every pixel of the region, the rectangle ones the rectangle).
template <class W = void, class P>
Decoded decode(EncodingKind kind, std::span<const std::byte> message, Image<P>& image, const Region& region,
               Combine mode, const P* base = nullptr) {
  using V = WireOf<W, P>;
  Decoded d;
  switch (kind) {
    case EncodingKind::full:
      d.pixels = FullEncoding::decode<V>(message, image, region, mode, base);
      d.bounds = region.rect;
      break;
    case EncodingKind::rect: d.bounds = RectEncoding::decode<V>(message, image, region, mode, d.pixels, base); break;
    case EncodingKind::run_length:
      d.pixels = RunLengthEncoding::decode<V>(message, image, region, mode, base);
      d.bounds = region.rect;
      break;
    case EncodingKind::rect_run_length:
      d.bounds = RectRunLengthEncoding::decode<V>(message, image, region, mode, d.pixels, base);
      break;
    case EncodingKind::adaptive: d.bounds = AutoEncoding::decode<V>(message, image, region, mode, d.pixels, base); break;
    case EncodingKind::count: throw std::invalid_argument("decode: not an encoding kind");
  }
  return d;
}

// The longest message `encoding` can make for the pixels of `region` in an image `image_width`
// wide with wire pixels of `wire_pixel_bytes`: what a receive buffer must hold. Includes room
// for a rectangle header of up to 64 bytes and run codes for alternating runs.
inline std::size_t max_message_bytes(EncodingKind encoding, const Region& region, std::int64_t image_width,
                                     std::size_t wire_pixel_bytes) {
  constexpr std::size_t kHeaderRoom = 64;
  const auto n = static_cast<std::size_t>(pixel_count(region, image_width));
  const std::size_t pixels = n * wire_pixel_bytes;
  // Run codes: at most n + 1 runs of 2 bytes, and 4 bytes more for each run split at 65535.
  const std::size_t codes = 2 * (n + 1) + 4 * (n / 65535 + 1);
  return (encoding == EncodingKind::full ? 0 : kHeaderRoom) + pixels + (traits(encoding).sends_runs ? codes : 0);
}

}  // namespace sortlast
