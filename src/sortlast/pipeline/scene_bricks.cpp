#include "sortlast/base/clock.hpp"
#include "sortlast/pipeline/scene_bricks.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <type_traits>

#include "sortlast/partition/read_partition.hpp"
#include "sortlast/render/raycast.hpp"

namespace sortlast {
namespace {

// Zero voxels stored as `type` (one of the caller's voxel types).
VoxelArray zero_voxels(VoxelType type, std::int64_t count) {
  const auto n = static_cast<std::size_t>(count);
  switch (type) {
    case VoxelType::uint8: return VoxelArray(std::vector<std::uint8_t>(n));
    case VoxelType::int8: return VoxelArray(std::vector<std::int8_t>(n));
    case VoxelType::uint16: return VoxelArray(std::vector<std::uint16_t>(n));
    case VoxelType::int16: return VoxelArray(std::vector<std::int16_t>(n));
    default: return VoxelArray(std::vector<float>(n));
  }
}

// The range of the finite values among the voxels of `box`, in an array of T covering `from`,
// and the count of the non-finite ones.
template <class T>
void census_box(const T* values, const Box3& from, const Box3& box, VoxelCensus& census) {
  if (box.empty()) return;
  const std::int64_t fx = from.hi[0] - from.lo[0], fxy = fx * (from.hi[1] - from.lo[1]);
  double lo = census.min_value, hi = census.max_value;
  for (std::int64_t z = box.lo[2]; z < box.hi[2]; ++z)
    for (std::int64_t y = box.lo[1]; y < box.hi[1]; ++y) {
      const T* row = values + (z - from.lo[2]) * fxy + (y - from.lo[1]) * fx - from.lo[0];
      for (std::int64_t x = box.lo[0]; x < box.hi[0]; ++x) {
        const T v = row[x];
        if constexpr (std::is_floating_point_v<T>) {
          if (std::isnan(v)) {
            ++census.nan_voxels;
            continue;
          }
          if (std::isinf(v)) {
            ++census.infinite_voxels;
            continue;
          }
        }
        lo = std::min(lo, static_cast<double>(v));
        hi = std::max(hi, static_cast<double>(v));
      }
    }
  census.min_value = lo;
  census.max_value = hi;
}

}  // namespace

SceneBricks::SceneBricks(Partition partition) : part_(std::move(partition)) {}

void SceneBricks::next_step(Partition next) {
  if (callers()) throw std::logic_error("next_step() is for the k-d bricks of a series, not the caller's bricks");
  if (next.info.dims != part_.info.dims || next.brick.origin != part_.brick.origin || next.brick.dims != part_.brick.dims)
    throw std::logic_error("next_step(): the step's bricks are not these");
  part_ = std::move(next);
}

SceneBricks::SceneBricks(Communicator& comm, const CallerBrickSpec& spec, const void* voxels) : rank_(comm.rank()) {
  const double start = seconds_now();
  std::string error;
  if (voxels == nullptr && !spec.voxels.empty())
    error = "rank " + std::to_string(comm.rank()) + " gives its brick's voxels as a null pointer";
  if (const std::string agreed = agreed_error(comm, error); !agreed.empty()) throw std::invalid_argument(agreed);
  layout_ = std::make_unique<BrickLayout>(BrickLayout::agree(comm, spec));
  exchange_ = std::make_unique<GhostExchange>(*layout_, rank_);
  part_.info.dims = layout_->dims();
  part_.info.spacing = layout_->spacing();
  part_.info.source = "the caller's bricks";
  part_.read.how = "the caller's bricks";
  part_.read.counted_voxels = box_voxels(layout_->voxels(rank_));
  Brick& b = part_.brick;
  b.owned = layout_->samples(rank_);
  const Box3 stored = layout_->stored(rank_);
  b.origin = stored.lo;
  for (int a = 0; a < 3; ++a) b.dims[a] = stored.hi[a] - stored.lo[a];
  if (stored.empty()) b.dims = {0, 0, 0};
  b.voxels = zero_voxels(layout_->type(), box_voxels(stored));
  reload(comm, voxels);
  part_.seconds = seconds_now() - start;
}

SceneBricks::~SceneBricks() = default;
SceneBricks::SceneBricks(SceneBricks&&) noexcept = default;
SceneBricks& SceneBricks::operator=(SceneBricks&&) noexcept = default;

void SceneBricks::reload(Communicator& comm, const void* voxels) {
  if (!layout_) throw std::logic_error("only the caller's bricks can be read again");
  Brick& b = part_.brick;
  VoxelCensus census;
  b.voxels.visit([&](auto values) {
    using T = std::remove_const_t<typename decltype(values)::element_type>;
    exchange_->fill(comm, voxels, std::as_writable_bytes(values));
    if (voxels != nullptr)
      census_box(static_cast<const T*>(voxels), layout_->given(rank_), layout_->voxels(rank_), census);
  });
  mask_infinite(b.voxels);
  const double lo = comm.min(census.min_value), hi = comm.max(census.max_value);
  const bool any = lo <= hi;
  part_.info.min_value = any ? static_cast<float>(lo) : 0.0f;
  part_.info.max_value = any ? static_cast<float>(hi) : 0.0f;
  part_.info.nan_voxels = comm.sum(census.nan_voxels);
  part_.info.infinite_voxels = comm.sum(census.infinite_voxels);
}

Box3 SceneBricks::counted() const {
  if (layout_) return layout_->voxels(rank_);
  return counted_voxels(part_.brick.owned, part_.info.dims);
}

std::vector<int> SceneBricks::order(const Camera& camera) const {
  if (layout_) return layout_->order(camera, frame());
  return visibility_order(part_.tree, camera, frame());
}

}  // namespace sortlast
