// A brick: the part of a volume one rank renders, with the ghost voxels around it that trilinear
// interpolation and gradients need; and the partitioning phase that hands bricks to ranks.
#pragma once

#include <array>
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
  float min_value = 0, max_value = 0;       // the range of the finite voxels
  std::int64_t nan_voxels = 0, infinite_voxels = 0;  // non-finite voxels, rendered transparent
  std::string source;
  // Where voxel (0, 0, 0) lies in the data's own coordinates (the file's origin; else 0): voxel v
  // is at origin + v * spacing there, the coordinates of the bounds and of the clip box and planes.
  Vec3d origin{0, 0, 0};

  // The data's bounds: x0, x1, y0, y1, z0, z1 (ParaView's order), first voxel to last.
  std::array<double, 6> bounds() const {
    std::array<double, 6> b{};
    for (std::size_t a = 0; a < 3; ++a) {
      b[2 * a] = origin[a];
      b[2 * a + 1] = origin[a] + static_cast<double>(dims[a] - 1) * spacing[a];
    }
    return b;
  }
};

// Ghost layers stored around a brick's owned box: 1 covers trilinear interpolation of the
// values (which needs hi) and of central-difference gradients (which need lo-1 and hi+1).
inline constexpr int kGhostVoxels = 1;

struct Brick {
  Box3 owned;                // sample positions this brick owns, [lo, hi) in voxel coordinates
  Dims3 origin{0, 0, 0};     // volume voxel index of stored voxel (0, 0, 0)
  Dims3 dims{0, 0, 0};       // stored voxels per axis
  VoxelArray voxels;         // dims product values, x fastest, in their compact type

  // The number of stored voxels.
  std::int64_t voxel_count() const { return dims[0] * dims[1] * dims[2]; }
};

// The voxels a brick owning `owned` stores: [lo - ghost, hi + ghost] clipped to the volume, as
// a half-open voxel index box.
Box3 stored_voxels(const Box3& owned, const Dims3& volume_dims, int ghost = kGhostVoxels);

// The voxels a brick owning `owned` counts for whole-volume tallies: [lo, hi), and also the
// volume's last voxel on an axis where hi reaches it (n - 1), so that the bricks of a k-d tree
// count every voxel exactly once.
Box3 counted_voxels(const Box3& owned, const Dims3& volume_dims);

// Copies the brick of `volume` that owns `owned`, with its ghost voxels.
Brick extract_brick(const Volume& volume, const Box3& owned, int ghost = kGhostVoxels);

// The description of `volume` that every rank gets (everything but the voxels).
VolumeInfo volume_info(const Volume& volume);

// How this rank came by its brick (read_partition fills it; distribute_volume leaves it empty).
struct BrickReadReport {
  std::string how;                      // "positioned reads", "inflated on rank 0", "generated"
  std::int64_t counted_voxels = 0;      // voxels this rank counted: each voxel is counted by one rank
  std::int64_t staging_peak_bytes = 0;  // the largest buffers held at once besides the brick
};

struct Partition {
  VolumeInfo info;
  KdTree tree;       // the same on every rank; brick r belongs to rank r
  Brick brick;       // this rank's brick
  double seconds = 0;       // the partitioning phase's wall time on this rank (all of it)
  double read_seconds = 0;  // of `seconds`, reading, generating or receiving the brick's voxels
  BrickReadReport read;
};

// Collective over `comm`. Rank 0 passes the loaded volume (other ranks pass nullptr): it
// broadcasts the volume's description, every rank builds the same k-d tree of comm.size()
// bricks, and rank 0 sends each rank its brick with ghost voxels (tagged messages).
Partition distribute_volume(Communicator& comm, const Volume* volume_on_root,
                            int ghost = kGhostVoxels);

}  // namespace sortlast
