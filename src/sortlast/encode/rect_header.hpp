// The bounding-rectangle header shared by encodings `rect` and `rect_run_length`: four uint16,
// x0 y0 x1 y1, half-open, all zero for an empty rectangle.
#pragma once

#include "sortlast/encode/wire.hpp"

namespace sortlast {

// Appends the header for `rect` (which must lie within 0..65535).
inline void put_rect(Bytes& out, const Rect& rect) {
  const Rect r = rect.empty() ? Rect{} : rect;
  for (std::int64_t v : {r.x0, r.y0, r.x1, r.y1}) put_u16(out, static_cast<std::uint16_t>(v));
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

// The four header fields as they are, unchecked.
inline Rect read_rect_fields(std::span<const std::byte> message) {
  if (message.size() < kRectHeaderBytes)
    throw WireError("message of " + std::to_string(message.size()) + " bytes is shorter than the 8-byte rectangle header");
  return {get_u16(message.data()), get_u16(message.data() + 2), get_u16(message.data() + 4), get_u16(message.data() + 6)};
}

// Reads the header and checks it against the promised region (see check_rect).
inline Rect get_rect(std::span<const std::byte> message, const Region& region) {
  return check_rect(read_rect_fields(message), region);
}

}  // namespace sortlast
