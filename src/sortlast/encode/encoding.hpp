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

// Every encoding, in EncodingKind order: the one list a new encoding joins (beside its row in
// kEncodingTraits). Each is a struct with `kind`, encode(image, region, bounds, out),
// decode(message, image, region, mode, base) returning Decoded, and max_bytes(pixels, wire
// bytes); the static_assert below refuses a list that misses a kind or disorders them.
template <class... E>
struct EncodingList {
  static constexpr std::size_t size = sizeof...(E);
  static constexpr bool in_kind_order() {
    std::size_t i = 0;
    return ((static_cast<std::size_t>(E::kind) == i++) && ...);
  }
  // Calls f(E{}) for the encoding of `kind`; throws std::invalid_argument for no encoding.
  template <class F>
  static decltype(auto) visit(EncodingKind kind, F&& f) {
    return visit_at<0, E...>(kind, f);
  }

 private:
  template <std::size_t I, class First, class... Rest, class F>
  static decltype(auto) visit_at(EncodingKind kind, F& f) {
    if (static_cast<std::size_t>(kind) == I) return f(First{});
    if constexpr (sizeof...(Rest) > 0) return visit_at<I + 1, Rest...>(kind, f);
    else throw std::invalid_argument("not an encoding kind");
  }
};

using Encodings = EncodingList<FullEncoding, RectEncoding, RunLengthEncoding, RectRunLengthEncoding, AutoEncoding>;
static_assert(Encodings::size == kEncodingKindCount && Encodings::in_kind_order(),
              "Encodings needs one encoding per EncodingKind, in enumerator order");

// Appends to `out` the message carrying the pixels of `region` of `image` (an Image or an
// ImageView). `bounds` must hold every non-blank pixel of the region; only the rectangle
// encodings look at it.
template <class W = void, class Img>
void encode(EncodingKind kind, const Img& image, const Region& region, const Rect& bounds, Bytes& out) {
  using V = WireOf<W, typename Img::pixel_type>;
  Encodings::visit(kind, [&](auto e) { decltype(e)::template encode<V>(image, region, bounds, out); });
}

// Decodes a message promised to carry `region` and combines it into `image`. Throws WireError
// for a malformed message; never touches pixels outside the region. With `base` (a buffer of
// the image's size, not null), the message is combined with base's pixels instead of the
// image's own, which are overwritten where the message reaches (combine_span_from; the full and
// run-length encodings reach every pixel of the region, the rectangle ones the rectangle).
template <class W = void, class P>
Decoded decode(EncodingKind kind, std::span<const std::byte> message, Image<P>& image, const Region& region,
               Combine mode, const P* base = nullptr) {
  using V = WireOf<W, P>;
  return Encodings::visit(kind, [&](auto e) { return decltype(e)::template decode<V>(message, image, region, mode, base); });
}

// The longest message `encoding` can make for the pixels of `region` in an image `image_width`
// wide with wire pixels of `wire_pixel_bytes`: what a receive buffer must hold.
inline std::size_t max_message_bytes(EncodingKind encoding, const Region& region, std::int64_t image_width,
                                     std::size_t wire_pixel_bytes) {
  const auto n = static_cast<std::size_t>(pixel_count(region, image_width));
  return Encodings::visit(encoding, [&](auto e) { return decltype(e)::max_bytes(n, wire_pixel_bytes); });
}

}  // namespace sortlast
