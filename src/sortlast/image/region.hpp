// A Region is the set of pixels of an image that one rank owns at some point of compositing:
// the pixels of a rectangle whose row-major linear index y * width + x (or, for a region of
// `rows`, whose row y) is congruent to `phase` modulo `stride`. The halves schedule uses stride 1
// (a plain rectangle); the interleaved schedules keep the whole image as the rectangle and
// double the stride at every stage, over single pixels (bsi) or whole rows (bsir).
//
// The pixels of a region have one order, increasing linear index, which every encoder and decoder
// follows. That order is walked row by row as spans of equally spaced pixels.
#pragma once

#include <cstdint>
#include <stdexcept>

#include "sortlast/image/rect.hpp"

namespace sortlast {

// `count` pixels at linear indices start, start + step, start + 2 * step, ...
struct Span {
  std::int64_t start = 0;
  std::int64_t count = 0;
  std::int64_t step = 1;
};

struct Region {
  Rect rect;
  std::int64_t phase = 0;   // in [0, stride)
  std::int64_t stride = 1;  // >= 1
  bool rows = false;        // phase and stride count rows, not pixels (false whenever stride is 1)

  friend bool operator==(const Region&, const Region&) = default;
};

inline Region whole_image(std::int64_t width, std::int64_t height) { return {{0, 0, width, height}, 0, 1}; }

// The first row at or below row `y` that `region`, a region of rows, holds (ignoring its
// rectangle's bottom).
inline std::int64_t first_row_from(const Region& region, std::int64_t y) {
  const std::int64_t s = region.stride;
  return y + ((region.phase - y) % s + s) % s;
}

// The pixels of `region` in row `y` restricted to columns [x0, x1), as one span (count may be 0).
inline Span row_span(const Region& region, std::int64_t image_width, std::int64_t y, std::int64_t x0,
                     std::int64_t x1) {
  const std::int64_t base = y * image_width;
  if (x1 <= x0) return {base + x0, 0, region.stride};
  if (region.stride == 1) return {base + x0, x1 - x0, 1};
  if (region.rows) return {base + x0, y % region.stride == region.phase ? x1 - x0 : 0, 1};
  const std::int64_t s = region.stride;
  std::int64_t offset = (region.phase - (base + x0)) % s;
  if (offset < 0) offset += s;
  const std::int64_t first = x0 + offset;
  if (first >= x1) return {base + first, 0, s};
  return {base + first, (x1 - 1 - first) / s + 1, s};
}

// Calls f(span) for each row of `region` within `clip`, top to bottom.
template <class F>
void for_each_span(const Region& region, const Rect& clip, std::int64_t image_width, F&& f) {
  const Rect r = intersect(region.rect, clip);
  for (std::int64_t y = r.y0; y < r.y1; ++y) {
    const Span s = row_span(region, image_width, y, r.x0, r.x1);
    if (s.count > 0) f(s);
  }
}

// The number of pixels of `region` inside `clip`.
inline std::int64_t pixel_count(const Region& region, const Rect& clip, std::int64_t image_width) {
  const Rect r = intersect(region.rect, clip);
  if (region.stride == 1 || r.empty()) return r.area();
  if (region.rows) {
    const auto below = [&](std::int64_t y) {  // rows of the class above row 0 and below y
      return y > region.phase ? (y - region.phase - 1) / region.stride + 1 : 0;
    };
    return (below(r.y1) - below(r.y0)) * r.width();
  }
  std::int64_t n = 0;
  for_each_span(region, r, image_width, [&](const Span& s) { n += s.count; });
  return n;
}

inline std::int64_t pixel_count(const Region& region, std::int64_t image_width) {
  return pixel_count(region, region.rect, image_width);
}

inline bool is_empty(const Region& region) { return region.rect.empty(); }

// The pixels in both regions, as a region (empty when none): the rectangles' overlap, and the
// linear indices (or rows) congruent to both phases, found by the Chinese remainder theorem.
// Throws std::logic_error for a region of pixels and one of rows, both strided (no schedule
// makes both).
inline Region intersect(const Region& a, const Region& b) {
  const Rect r = intersect(a.rect, b.rect);
  if (r.empty()) return {};
  if (a.stride == 1) return {r, b.phase, b.stride, b.rows};
  if (b.stride == 1) return {r, a.phase, a.stride, a.rows};
  if (a.rows != b.rows) throw std::logic_error("the intersection of a region of pixels and a region of rows");
  std::int64_t g = a.stride, h = b.stride;
  while (h != 0) {
    const std::int64_t t = g % h;
    g = h;
    h = t;
  }
  if ((a.phase - b.phase) % g != 0) return {};
  const std::int64_t lcm = a.stride / g * b.stride;
  std::int64_t x = a.phase;
  while (x % b.stride != b.phase) x += a.stride;  // at most b.stride / g steps
  return {r, x % lcm, lcm, a.rows};
}

}  // namespace sortlast
