// Binary-swap over interleaved pixels (the paper's BSLC static load balance): instead of a half of
// its rectangle a rank keeps every other pixel of its region in wire order, so the region
// (phase, stride) of the image's linear index splits into (phase, 2 stride) and
// (phase + stride, 2 stride). Non-blank pixels clustered in one part of the image are so spread
// evenly over all ranks.
#include "sortlast/schedule/schedule.hpp"

namespace sortlast {
namespace {

RegionSplit split_interleaved(const Region& owned) {
  return {{owned.rect, owned.phase, owned.stride * 2}, {owned.rect, owned.phase + owned.stride, owned.stride * 2}};
}

}  // namespace

Plan interleaved_plan(std::int64_t width, std::int64_t height, std::span<const int> order, int rank) {
  return binary_swap_plan(ScheduleKind::interleaved, whole_image(width, height), order, rank, split_interleaved);
}

}  // namespace sortlast
