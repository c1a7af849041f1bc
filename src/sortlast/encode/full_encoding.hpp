// Encoding `full`: every pixel of the region in wire order, nothing else. The receiver knows the
// region, so the message length alone is checked: exactly count * sizeof(W) bytes.
#pragma once

#include "sortlast/encode/encoding_kind.hpp"
#include "sortlast/encode/wire.hpp"

namespace sortlast {

struct FullEncoding {
  static constexpr EncodingKind kind = EncodingKind::full;

  // Appends the pixels of `region` of `image` to `out`, as wire pixels W (no bounds needed).
  template <class W, class Img>
  static void encode(const Img& image, const Region& region, const Rect& /*bounds*/, Bytes& out) {
    put_region<W>(out, image, region, region.rect);
  }

  // The longest message for `pixels` pixels of `wire_bytes` each.
  static constexpr std::size_t max_bytes(std::size_t pixels, std::size_t wire_bytes) { return pixels * wire_bytes; }

  // Combines the message into `region` of `image`; returns the region's rectangle and the
  // number of pixels combined.
  // Throws WireError when the length is not that of the region.
  // With `base`, as combine_span_from.
  template <class W, class P>
  static Decoded decode(std::span<const std::byte> message, Image<P>& image, const Region& region, Combine mode,
                        const P* base = nullptr) {
    const std::int64_t count = pixel_count(region, image.width());
    if (message.size() != static_cast<std::size_t>(count) * sizeof(W))
      throw WireError("full message of " + std::to_string(message.size()) + " bytes for a region of " +
                      std::to_string(count) + " pixels of " + std::to_string(sizeof(W)) + " bytes");
    combine_region<P, W>(message.data(), image, region, region.rect, mode, base);
    return {region.rect, count};
  }
};

}  // namespace sortlast
