// The bricks a frame loop renders: this rank's brick with its ghost voxels, what every rank
// knows of the volume, and the ranks' visibility order for a view. Either the k-d bricks of
// read_partition (every rank reading its own brick of a named volume or a file) or the caller's
// own bricks (see brick_layout.hpp), whose ghost voxels come from the neighbouring ranks.
#pragma once

#include <memory>
#include <vector>

#include "sortlast/comm/communicator.hpp"
#include "sortlast/partition/brick.hpp"
#include "sortlast/pipeline/brick_layout.hpp"
#include "sortlast/render/camera.hpp"

namespace sortlast {

class SceneBricks {
 public:
  // The k-d bricks of read_partition or distribute_volume (brick r on rank r).
  explicit SceneBricks(Partition partition);
  // The caller's bricks, collectively over `comm`: `voxels` is this rank's array (the voxels of
  // spec.voxels grown by spec.ghost and clipped to the volume, x fastest, of spec.type), read
  // now and by reload() only. Throws std::invalid_argument with the same message on every rank
  // for a null `voxels` on a rank with a brick or a layout BrickLayout::agree refuses.
  SceneBricks(Communicator& comm, const CallerBrickSpec& spec, const void* voxels);
  ~SceneBricks();
  SceneBricks(SceneBricks&&) noexcept;
  SceneBricks& operator=(SceneBricks&&) noexcept;

  // The caller's bricks only: reads this rank's array again at `voxels` (same layout), exchanges
  // the ghost voxels and reduces the value range again. Collective; allocates nothing.
  void reload(Communicator& comm, const void* voxels);

  // The k-d bricks only: takes `next`, the following step of a series read with these bricks'
  // tree (SeriesReader), in place of the voxels and what is known of them. A frame loop over
  // these bricks must prepare() again before its next frame.
  void next_step(Partition next);

  const Partition& partition() const { return part_; }
  const VolumeInfo& info() const { return part_.info; }
  const Brick& brick() const { return part_.brick; }
  VolumeFrame frame() const { return {part_.info.dims, part_.info.spacing}; }
  // Whether these are the caller's bricks (else k-d bricks).
  bool callers() const { return layout_ != nullptr; }
  // Whether this rank's brick owns samples (else its subimage is always blank).
  bool owns_samples() const { return !part_.brick.owned.empty(); }
  // The voxels this rank counts for whole-volume tallies (global voxel indices, within the
  // stored ones): over all ranks, every voxel of the volume exactly once.
  Box3 counted() const;

  // The ranks front to back for `camera`. Throws std::invalid_argument (alike on every rank)
  // when the caller's bricks admit no order for this perspective view.
  std::vector<int> order(const Camera& camera) const;

 private:
  Partition part_;
  std::unique_ptr<BrickLayout> layout_;
  std::unique_ptr<GhostExchange> exchange_;
  int rank_ = 0;
};

}  // namespace sortlast
