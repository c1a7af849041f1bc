// The bounding-rectangle header shared by encodings `rect`, `rect_run_length` and `auto`: four
// unsigned little-endian fields x0 y0 x1 y1, half-open, all zero for an empty rectangle. A field
// is as wide as the image needs, which both sides know: 16 bits (the paper's header) while
// width and height are at most 65535, 32 bits while they fit 32 bits, else 64 bits.
#pragma once

#include "sortlast/encode/wire.hpp"

namespace sortlast {

// The bytes of one header field for an image of `width` x `height` pixels: 2, 4 or 8.
inline std::size_t rect_field_bytes(std::int64_t width, std::int64_t height) {
  const std::int64_t side = std::max(width, height);
  if (side <= 0xffff) return 2;
  if (side <= 0xffffffffLL) return 4;
  return 8;
}

// The bytes of the whole header (four fields) for `image`.
template <class Img>
std::size_t rect_header_bytes(const Img& image) {
  return 4 * rect_field_bytes(image.width(), image.height());
}

// Appends x0 y0 x1 y1 as fields of `field_bytes` bytes each (values must fit).
inline void put_rect_fields(Bytes& out, std::int64_t x0, std::int64_t y0, std::int64_t x1, std::int64_t y1,
                            std::size_t field_bytes) {
  for (std::int64_t v : {x0, y0, x1, y1}) {
    const auto u = static_cast<std::uint64_t>(v);
    for (std::size_t b = 0; b < field_bytes; ++b) out.push_back(static_cast<std::byte>((u >> (8 * b)) & 0xff));
  }
}

// Appends the header for `rect`, a rectangle of `image`.
template <class Img>
void put_rect(Bytes& out, const Rect& rect, const Img& image) {
  const Rect r = rect.empty() ? Rect{} : rect;
  put_rect_fields(out, r.x0, r.y0, r.x1, r.y1, rect_field_bytes(image.width(), image.height()));
}

// Checks a received rectangle against the promised region: a non-empty rectangle must lie in
// region.rect and have x0 < x1, y0 < y1; anything else but all zeros is refused.
inline Rect check_rect(const Rect& r, const Region& region) {
  if (r == Rect{}) return r;
  if (r.x0 >= r.x1 || r.y0 >= r.y1 || !region.rect.contains(r))
    throw WireError("rectangle [" + std::to_string(r.x0) + "," + std::to_string(r.x1) + ")x[" +
                    std::to_string(r.y0) + "," + std::to_string(r.y1) + ") is not a non-empty part of the region [" +
                    std::to_string(region.rect.x0) + "," + std::to_string(region.rect.x1) + ")x[" +
                    std::to_string(region.rect.y0) + "," + std::to_string(region.rect.y1) + ")");
  return r;
}

// The four header fields of a message for `image` as they are, unchecked (a 64-bit field above
// the largest int64 reads as a negative number, which check_rect refuses).
template <class Img>
Rect read_rect_fields(std::span<const std::byte> message, const Img& image) {
  const std::size_t field = rect_field_bytes(image.width(), image.height());
  if (message.size() < 4 * field)
    throw WireError("message of " + std::to_string(message.size()) + " bytes is shorter than the " +
                    std::to_string(4 * field) + "-byte rectangle header");
  std::int64_t v[4];
  for (std::size_t i = 0; i < 4; ++i) {
    std::uint64_t u = 0;
    for (std::size_t b = 0; b < field; ++b) u |= std::uint64_t{std::to_integer<unsigned>(message[i * field + b])} << (8 * b);
    v[i] = static_cast<std::int64_t>(u);
  }
  return {v[0], v[1], v[2], v[3]};
}

// Reads the header and checks it against the promised region (see check_rect).
template <class Img>
Rect get_rect(std::span<const std::byte> message, const Region& region, const Img& image) {
  return check_rect(read_rect_fields(message, image), region);
}

}  // namespace sortlast
