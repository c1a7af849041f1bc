// Binary-swap over halves (Ma et al.; the paper's BS, BSBR and BSBRC): at every stage the owned
// rectangle is split across its longer side (the width on a tie) and the first half is the left
// or top one. On a W x H image with sides divisible enough, every stage halves the pixels owned.
#include "sortlast/schedule/schedule.hpp"

namespace sortlast {
namespace {

RegionSplit split_in_halves(const Region& owned) {
  Rect first = owned.rect, second = owned.rect;
  if (owned.rect.width() >= owned.rect.height()) {
    first.x1 = second.x0 = owned.rect.x0 + owned.rect.width() / 2;
  } else {
    first.y1 = second.y0 = owned.rect.y0 + owned.rect.height() / 2;
  }
  return {{first, 0, 1}, {second, 0, 1}};
}

}  // namespace

Plan halves_plan(std::int64_t width, std::int64_t height, std::span<const int> order, int rank) {
  return binary_swap_plan(ScheduleKind::halves, whole_image(width, height), order, rank, split_in_halves);
}

}  // namespace sortlast
