// Axis-aligned pixel rectangles, half-open: [x0, x1) x [y0, y1).
#pragma once

#include <algorithm>
#include <cstdint>

namespace sortlast {

struct Rect {
  std::int64_t x0 = 0, y0 = 0, x1 = 0, y1 = 0;

  std::int64_t width() const { return x1 > x0 ? x1 - x0 : 0; }
  std::int64_t height() const { return y1 > y0 ? y1 - y0 : 0; }
  std::int64_t area() const { return width() * height(); }
  bool empty() const { return x1 <= x0 || y1 <= y0; }
  bool contains(const Rect& r) const {
    return r.empty() || (r.x0 >= x0 && r.y0 >= y0 && r.x1 <= x1 && r.y1 <= y1);
  }
  friend bool operator==(const Rect&, const Rect&) = default;
};

// The overlap of two rectangles; empty rectangles are normalised to {0,0,0,0}.
inline Rect intersect(const Rect& a, const Rect& b) {
  Rect r{std::max(a.x0, b.x0), std::max(a.y0, b.y0), std::min(a.x1, b.x1), std::min(a.y1, b.y1)};
  return r.empty() ? Rect{} : r;
}

// The smallest rectangle holding both; an empty rectangle adds nothing.
inline Rect unite(const Rect& a, const Rect& b) {
  if (a.empty()) return b.empty() ? Rect{} : b;
  if (b.empty()) return a;
  return {std::min(a.x0, b.x0), std::min(a.y0, b.y0), std::max(a.x1, b.x1), std::max(a.y1, b.y1)};
}

// Calls f(y, x0, x1) for each row piece of `area` outside `hole`: the whole row where the hole
// does not reach it, else the parts left and right of the hole (either may be empty, x1 <= x0).
template <class F>
void for_each_row_outside(const Rect& area, const Rect& hole, F&& f) {
  for (std::int64_t y = area.y0; y < area.y1; ++y) {
    if (hole.empty() || y < hole.y0 || y >= hole.y1) {
      f(y, area.x0, area.x1);
      continue;
    }
    f(y, area.x0, std::min(area.x1, hole.x0));
    f(y, std::max(area.x0, hole.x1), area.x1);
  }
}

}  // namespace sortlast
