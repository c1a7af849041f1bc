// The interleaved split of the paper's BSLC (static load balance): instead of a tile of its
// rectangle, member j of a round keeps every k-th pixel of the owned region in wire order, so
// the region (phase, stride) of the image's linear index splits into (phase + j stride, k stride).
// Non-blank pixels clustered in one part of the image are so spread evenly over all ranks.
//
// The same over whole rows (bsir): member j keeps every k-th row of the owned rows. The balance
// is coarser by a row, but every region is whole rows of the image in its own order, so the
// rounds read the caller's pixels where they lie and every final piece lands in place (a row
// class of the image) with nothing to reorder before or restore after.
#include "sortlast/schedule/schedule.hpp"

namespace sortlast {

std::vector<Region> split_interleaved(const Region& owned, int k) {
  std::vector<Region> parts;
  parts.reserve(static_cast<std::size_t>(k));
  for (int j = 0; j < k; ++j) parts.push_back(Region{owned.rect, owned.phase + j * owned.stride, owned.stride * k});
  return parts;
}

std::vector<Region> split_interleaved_rows(const Region& owned, int k) {
  std::vector<Region> parts;
  parts.reserve(static_cast<std::size_t>(k));
  for (int j = 0; j < k; ++j)
    parts.push_back(Region{owned.rect, owned.phase + j * owned.stride, owned.stride * k, true});
  return parts;
}

}  // namespace sortlast
