// A brick: the part of a volume one rank renders, with the ghost voxels around it that trilinear
// interpolation and gradients need; and the partitioning phase that hands bricks to ranks.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "sortlast/comm/communicator.hpp"
#include "sortlast/partition/kd_tree.hpp"
#include "sortlast/volume/volume.hpp"

namespace sortlast {

// What every rank knows about the whole volume.
struct VolumeInfo {
  Dims3 dims{0, 0, 0};
  Vec3d spacing{1, 1, 1};
  float min_value = 0, max_value = 0;
  std::string source;
};

// Ghost layers stored around a brick's owned box: 1 covers trilinear interpolation of the
// values (which needs hi) and of central-difference gradients (which need lo-1 and hi+1).
inline constexpr int kGhostVoxels = 1;

struct Brick {
  Box3 owned;                // sample positions this brick owns, [lo, hi) in voxel coordinates
  Dims3 origin{0, 0, 0};     // volume voxel index of stored voxel (0, 0, 0)
  Dims3 dims{0, 0, 0};       // stored voxels per axis
  std::vector<float> voxels; // dims product values, x fastest

  // The number of stored voxels.
  std::int64_t voxel_count() const { return dims[0] * dims[1] * dims[2]; }
};

// The voxels a brick owning `owned` stores: [lo - ghost, hi + ghost] clipped to the volume, as
// a half-open voxel index box.
Box3 stored_voxels(const Box3& owned, const Dims3& volume_dims, int ghost = kGhostVoxels);

// Copies the brick of `volume` that owns `owned`, with its ghost voxels.
Brick extract_brick(const Volume& volume, const Box3& owned, int ghost = kGhostVoxels);

// The description of `volume` that every rank gets (everything but the voxels).
VolumeInfo volume_info(const Volume& volume);

struct Partition {
  VolumeInfo info;
  KdTree tree;       // the same on every rank; brick r belongs to rank r
  Brick brick;       // this rank's brick
  double seconds = 0;  // the partitioning phase's wall time on this rank
};

// Collective over `comm`. Rank 0 passes the loaded volume (other ranks pass nullptr): it
// broadcasts the volume's description, every rank builds the same k-d tree of comm.size()
// bricks, and rank 0 sends each rank its brick with ghost voxels (tagged messages).
Partition distribute_volume(Communicator& comm, const Volume* volume_on_root,
                            int ghost = kGhostVoxels);

}  // namespace sortlast
