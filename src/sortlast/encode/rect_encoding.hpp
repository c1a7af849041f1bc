// Encoding `rect` (the paper's BSBR): the rectangle header, then every pixel of the region inside
// the sender's bounding rectangle, blank or not.
#pragma once

#include "sortlast/encode/encoding_kind.hpp"
#include "sortlast/encode/rect_header.hpp"

namespace sortlast {

struct RectEncoding {
  static constexpr EncodingKind kind = EncodingKind::rect;

  // The longest message for `pixels` pixels of `wire_bytes` each.
  static constexpr std::size_t max_bytes(std::size_t pixels, std::size_t wire_bytes) {
    return kHeaderRoom + pixels * wire_bytes;
  }

  // Appends the message for the pixels of `region` within `bounds` (a rectangle known to hold
  // every non-blank pixel of the region), as wire pixels W.
  template <class W, class Img>
  static void encode(const Img& image, const Region& region, const Rect& bounds, Bytes& out) {
    const Rect r = intersect(bounds, region.rect);
    put_rect(out, r, image);
    put_region<W>(out, image, region, r);
  }

  // Combines the body that follows an already checked rectangle `r` into `image`; returns the
  // pixels combined. Throws WireError when the length does not match the rectangle.
  template <class W, class P>
  static std::int64_t decode_body(std::span<const std::byte> body, const Rect& r, Image<P>& image, const Region& region,
                                  Combine mode, const P* base = nullptr) {
    const std::int64_t count = pixel_count(region, r, image.width());
    if (body.size() != static_cast<std::size_t>(count) * sizeof(W))
      throw WireError("rectangle message carries " + std::to_string(body.size()) + " pixel bytes but its rectangle holds " +
                      std::to_string(count) + " pixels of " + std::to_string(sizeof(W)) + " bytes");
    combine_region<P, W>(body.data(), image, region, r, mode, base);
    return count;
  }

  // Combines the message into `image`; returns the rectangle received and the pixels combined.
  // Throws WireError when the rectangle leaves the region or the length does not match it.
  template <class W, class P>
  static Decoded decode(std::span<const std::byte> message, Image<P>& image, const Region& region, Combine mode,
                     const P* base = nullptr) {
    const Rect r = get_rect(message, region, image);
    return {r, decode_body<W>(message.subspan(rect_header_bytes(image)), r, image, region, mode, base)};
  }
};

}  // namespace sortlast
