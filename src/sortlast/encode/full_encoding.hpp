// Encoding `full`: every pixel of the region in wire order, nothing else. The receiver knows the
// region, so the message length alone is checked: exactly count * sizeof(P) bytes.
#pragma once

#include "sortlast/encode/wire.hpp"

namespace sortlast {

struct FullEncoding {
  // Appends the pixels of `region` of `image` to `out`.
  template <class P>
  static void encode(const Image<P>& image, const Region& region, Bytes& out) {
    out.reserve(out.size() + static_cast<std::size_t>(pixel_count(region, image.width())) * sizeof(P));
    for_each_span(region, region.rect, image.width(), [&](const Span& s) { put_span(out, image.data(), s); });
  }

  // Combines the message into `region` of `image`; returns the number of pixels combined.
  // Throws WireError when the length is not that of the region.
  template <class P>
  static std::int64_t decode(std::span<const std::byte> message, Image<P>& image, const Region& region,
                             Combine mode) {
    const std::int64_t count = pixel_count(region, image.width());
    if (message.size() != static_cast<std::size_t>(count) * sizeof(P))
      throw WireError("full message of " + std::to_string(message.size()) + " bytes for a region of " +
                      std::to_string(count) + " pixels of " + std::to_string(sizeof(P)) + " bytes");
    const std::byte* src = message.data();
    for_each_span(region, region.rect, image.width(), [&](const Span& s) {
      combine_span(image.data(), s, src, mode);
      src += static_cast<std::size_t>(s.count) * sizeof(P);
    });
    return count;
  }
};

}  // namespace sortlast
