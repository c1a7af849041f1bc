// The interleaved split of the paper's BSLC (static load balance): instead of a tile of its
// rectangle, member j of a round keeps every k-th pixel of the owned region in wire order, so
// the region (phase, stride) of the image's linear index splits into (phase + j stride, k stride).
// Non-blank pixels clustered in one part of the image are so spread evenly over all ranks.
#include "sortlast/schedule/schedule.hpp"

namespace sortlast {

std::vector<Region> split_interleaved(const Region& owned, int k) {
  std::vector<Region> parts;
  parts.reserve(static_cast<std::size_t>(k));
  for (int j = 0; j < k; ++j) parts.push_back(Region{owned.rect, owned.phase + j * owned.stride, owned.stride * k});
  return parts;
}

}  // namespace sortlast
