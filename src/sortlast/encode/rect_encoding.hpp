// Encoding `rect` (the paper's BSBR): the rectangle header, then every pixel of the region inside
// the sender's bounding rectangle, blank or not.
#pragma once

#include "sortlast/encode/rect_header.hpp"

namespace sortlast {

struct RectEncoding {
  // Appends the message for the pixels of `region` within `bounds` (a rectangle known to hold
  // every non-blank pixel of the region).
  template <class P>
  static void encode(const Image<P>& image, const Region& region, const Rect& bounds, Bytes& out) {
    const Rect r = intersect(bounds, region.rect);
    put_rect(out, r);
    out.reserve(out.size() + static_cast<std::size_t>(pixel_count(region, r, image.width())) * sizeof(P));
    for_each_span(region, r, image.width(), [&](const Span& s) { put_span(out, image.data(), s); });
  }

  // Combines the message into `image`; returns the rectangle received. Throws WireError when
  // the rectangle leaves the region or the length does not match it.
  template <class P>
  static Rect decode(std::span<const std::byte> message, Image<P>& image, const Region& region, Combine mode,
                     std::int64_t& pixels) {
    const Rect r = get_rect(message, region);
    const std::int64_t count = pixel_count(region, r, image.width());
    const auto body = message.subspan(kRectHeaderBytes);
    if (body.size() != static_cast<std::size_t>(count) * sizeof(P))
      throw WireError("rectangle message carries " + std::to_string(body.size()) + " pixel bytes but its rectangle holds " +
                      std::to_string(count) + " pixels of " + std::to_string(sizeof(P)) + " bytes");
    const std::byte* src = body.data();
    for_each_span(region, r, image.width(), [&](const Span& s) {
      combine_span(image.data(), s, src, mode);
      src += static_cast<std::size_t>(s.count) * sizeof(P);
    });
    pixels = count;
    return r;
  }
};

}  // namespace sortlast
