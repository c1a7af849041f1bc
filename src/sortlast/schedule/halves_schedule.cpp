// The rectangle split of binary-swap (Ma et al.; the paper's BS, BSBR and BSBRC) and of radix-k
// and direct-send: a rectangle is cut into a grid of a x b tiles with a * b = k, the pair chosen
// so that tiles are as square as possible (more columns on a tie). For k = 2 that is halving
// across the longer side, the width on a tie, the left or top half first. Tiles are numbered
// row by row. On a W x H image with sides divisible enough, every tile holds W H / k pixels.
#include <cmath>

#include "sortlast/schedule/schedule.hpp"

namespace sortlast {

std::vector<Region> split_tiles(const Region& owned, int k) {
  const Rect& r = owned.rect;
  const double w = static_cast<double>(std::max<std::int64_t>(r.width(), 1));
  const double h = static_cast<double>(std::max<std::int64_t>(r.height(), 1));
  int columns = 1;
  double best = INFINITY;
  for (int a = k; a >= 1; --a) {
    if (k % a != 0) continue;
    const double skew = std::abs(std::log((w / a) / (h / (k / a))));
    if (skew < best - 1e-12) {
      best = skew;
      columns = a;
    }
  }
  const int rows = k / columns;
  std::vector<Region> parts;
  parts.reserve(static_cast<std::size_t>(k));
  for (int j = 0; j < rows; ++j)
    for (int i = 0; i < columns; ++i) {
      const Rect tile{r.x0 + r.width() * i / columns, r.y0 + r.height() * j / rows, r.x0 + r.width() * (i + 1) / columns,
                      r.y0 + r.height() * (j + 1) / rows};
      parts.push_back(Region{tile.empty() ? Rect{} : tile, 0, 1});
    }
  return parts;
}

}  // namespace sortlast
