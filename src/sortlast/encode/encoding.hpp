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
template <class W = void, class P>
void encode(EncodingKind kind, const Image<P>& image, const Region& region, const Rect& bounds, Bytes& out) {
  using V = WireOf<W, P>;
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
// for a malformed message; never touches pixels outside the region.
template <class W = void, class P>
Decoded decode(EncodingKind kind, std::span<const std::byte> message, Image<P>& image, const Region& region,
               Combine mode) {
  using V = WireOf<W, P>;
  Decoded d;
  switch (kind) {
    case EncodingKind::full:
      d.pixels = FullEncoding::decode<V>(message, image, region, mode);
      d.bounds = region.rect;
      break;
    case EncodingKind::rect: d.bounds = RectEncoding::decode<V>(message, image, region, mode, d.pixels); break;
    case EncodingKind::run_length:
      d.pixels = RunLengthEncoding::decode<V>(message, image, region, mode);
      d.bounds = region.rect;
      break;
    case EncodingKind::rect_run_length:
      d.bounds = RectRunLengthEncoding::decode<V>(message, image, region, mode, d.pixels);
      break;
    case EncodingKind::adaptive: d.bounds = AutoEncoding::decode<V>(message, image, region, mode, d.pixels); break;
    case EncodingKind::count: throw std::invalid_argument("decode: not an encoding kind");
  }
  return d;
}

}  // namespace sortlast
