// Encoding `rect_run_length` (the paper's BSBRC): the rectangle header; when the rectangle is not
// empty, run lengths of the region's pixels inside it and the non-blank pixels, laid out as in
// `run_length`.
#pragma once

#include "sortlast/encode/rect_header.hpp"
#include "sortlast/encode/run_length_encoding.hpp"

namespace sortlast {

struct RectRunLengthEncoding {
  static constexpr EncodingKind kind = EncodingKind::rect_run_length;

  // The longest message for `pixels` pixels of `wire_bytes` each.
  static constexpr std::size_t max_bytes(std::size_t pixels, std::size_t wire_bytes) {
    return RunLengthEncoding::max_bytes(pixels, wire_bytes);
  }

  // Appends the message for the pixels of `region` within `bounds` (a rectangle known to hold
  // every non-blank pixel of the region), as wire pixels W.
  template <class W, class Img>
  static void encode(const Img& image, const Region& region, const Rect& bounds, Bytes& out) {
    const Rect r = intersect(bounds, region.rect);
    put_rect(out, r, image);
    if (!r.empty()) detail::encode_runs<W>(image, region, r, out);
  }

  // Combines the body that follows an already checked rectangle `r` into `image`; returns the
  // non-blank pixels combined. Throws WireError for codes and lengths that do not fit `r`.
  template <class W, class P>
  static std::int64_t decode_body(std::span<const std::byte> body, const Rect& r, Image<P>& image, const Region& region,
                                  Combine mode, const P* base = nullptr) {
    std::size_t code_bytes = 0;
    std::int64_t pixels = 0;
    detail::check_runs<W>(body, pixel_count(region, r, image.width()), code_bytes, pixels);
    detail::combine_runs<W>(body, code_bytes, image, region, r, mode, base);
    return pixels;
  }

  // Combines the message into `image`; returns the rectangle received and the non-blank pixels
  // combined. Throws WireError for a rectangle outside the region or codes and
  // lengths that do not fit it.
  template <class W, class P>
  static Decoded decode(std::span<const std::byte> message, Image<P>& image, const Region& region, Combine mode,
                     const P* base = nullptr) {
    const Rect r = get_rect(message, region, image);
    return {r, decode_body<W>(message.subspan(rect_header_bytes(image)), r, image, region, mode, base)};
  }
};

}  // namespace sortlast
