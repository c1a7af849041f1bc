// Encoding `auto`: for each message the smaller of `rect` and `rect_run_length`, chosen from the
// counts of one pass over the rectangle (its run lengths and non-blank pixels). `full` never
// needs choosing: it is `rect` over the whole region minus the rectangle header, and `rect` is
// sent instead. The choice costs no byte: a `rect` body is flagged by writing the rectangle's
// corners swapped (x1, y1, x0, y0), which no `rect_run_length` header can be. So an `auto`
// message is never longer than either of the two it picks from.
#pragma once

#include <algorithm>

#include "sortlast/encode/rect_encoding.hpp"
#include "sortlast/encode/rect_run_length_encoding.hpp"

namespace sortlast {

struct AutoEncoding {
  static constexpr EncodingKind kind = EncodingKind::adaptive;

  // The longest message for `pixels` pixels of `wire_bytes` each: never more than either choice.
  static constexpr std::size_t max_bytes(std::size_t pixels, std::size_t wire_bytes) {
    return std::max(RectEncoding::max_bytes(pixels, wire_bytes), RectRunLengthEncoding::max_bytes(pixels, wire_bytes));
  }

  // Appends the message for the pixels of `region` within `bounds` (a rectangle known to hold
  // every non-blank pixel of the region), as wire pixels W.
  template <class W, class Img>
  static void encode(const Img& image, const Region& region, const Rect& bounds, Bytes& out) {
    const Rect r = intersect(bounds, region.rect);
    if (r.empty()) return put_rect(out, r, image);
    thread_local Bytes codes;
    thread_local std::vector<Span> runs;
    codes.clear();
    runs.clear();
    const std::int64_t nonblank = detail::scan_runs(image, region, r, codes, runs);
    const std::size_t as_rect = static_cast<std::size_t>(pixel_count(region, r, image.width())) * sizeof(W);
    const std::size_t pixel_bytes = static_cast<std::size_t>(nonblank) * sizeof(W);
    if (codes.size() + pixel_bytes <= as_rect) {
      put_rect(out, r, image);
      put_bytes(out, codes.data(), codes.size());
      out.reserve(out.size() + pixel_bytes);
      put_spans<W>(out, image.data(), runs);
    } else {
      put_rect_fields(out, r.x1, r.y1, r.x0, r.y0, rect_field_bytes(image.width(), image.height()));
      put_region<W>(out, image, region, r);
    }
  }

  // Combines the message into `image`; returns the rectangle received and the pixels combined. Throws WireError as the decoders of `rect` and `rect_run_length` do.
  template <class W, class P>
  static Decoded decode(std::span<const std::byte> message, Image<P>& image, const Region& region, Combine mode,
                     const P* base = nullptr) {
    const Rect fields = read_rect_fields(message, image);
    const auto body = message.subspan(rect_header_bytes(image));
    if (fields.x0 > fields.x1 && fields.y0 > fields.y1) {
      const Rect r = check_rect(Rect{fields.x1, fields.y1, fields.x0, fields.y0}, region);
      return {r, RectEncoding::decode_body<W>(body, r, image, region, mode, base)};
    }
    const Rect r = check_rect(fields, region);
    return {r, RectRunLengthEncoding::decode_body<W>(body, r, image, region, mode, base)};
  }
};

}  // namespace sortlast
