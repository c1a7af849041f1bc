// The caller's own decomposition of a volume: every rank's box of owned voxels (for example one
// block of an MPI_Cart grid), agreed over the ranks and checked to tile the volume; the ghost
// voxels each brick's renderer needs, exchanged with the bricks that own them; and the bricks'
// visibility order for a view.
//
// A rank owning the voxels [lo, hi) owns the sample positions [lo, min(hi, n - 1)) of the
// renderer's global lattice (see partition/kd_tree.hpp), so the bricks own every sample exactly
// once, as k-d bricks do, and the composited image is the image of the whole volume.
#pragma once

#include <cstdint>
#include <vector>

#include "sortlast/comm/communicator.hpp"
#include "sortlast/partition/brick.hpp"
#include "sortlast/render/camera.hpp"
#include "sortlast/volume/voxel_type.hpp"

namespace sortlast {

// What one rank says of its brick.
struct CallerBrickSpec {
  Dims3 dims{0, 0, 0};      // the whole volume's voxels per axis
  Vec3d spacing{1, 1, 1};
  Box3 voxels;              // the voxels this rank owns, half-open global indices; empty: none
  VoxelType type = VoxelType::float32;  // uint8, int8, uint16, int16 or float32
  int ghost = 0;            // layers around `voxels` the caller's array holds too (clipped to the volume)
};

// The half-open intersection of two boxes (empty when they do not meet) and its voxel count.
Box3 intersection(const Box3& a, const Box3& b);
std::int64_t box_voxels(const Box3& box);

// The parts of `box` outside `cut`: at most six disjoint boxes whose union is box minus cut.
std::vector<Box3> box_minus(const Box3& box, const Box3& cut);

// Copies the voxels of `box` (inside both) from an array covering `from` to one covering `to`,
// both x fastest with `bytes` bytes a voxel.
void copy_box(const std::byte* src, const Box3& from, std::byte* dst, const Box3& to, const Box3& box,
              std::size_t bytes);

// Every rank's brick, the same on every rank.
class BrickLayout {
 public:
  // Collective: gathers every rank's `mine` and checks them alike on every rank (so that each
  // throws std::invalid_argument with the same message): one volume size, spacing and voxel type
  // on all ranks; boxes inside the volume that neither overlap nor leave holes; and a visibility
  // order for every orthographic view.
  static BrickLayout agree(Communicator& comm, const CallerBrickSpec& mine);
  // The same checks over a table of every rank's spec (rank r's at r), without communication.
  static BrickLayout check(std::vector<CallerBrickSpec> specs);

  int size() const { return static_cast<int>(specs_.size()); }
  const Dims3& dims() const { return specs_.front().dims; }
  const Vec3d& spacing() const { return specs_.front().spacing; }
  VoxelType type() const { return specs_.front().type; }
  const Box3& voxels(int rank) const { return spec(rank).voxels; }
  // The sample positions rank `rank` owns; the voxels its renderer reads (with ghosts); the
  // voxels its caller's array holds.
  Box3 samples(int rank) const;
  Box3 stored(int rank) const;
  Box3 given(int rank) const;

  // The ranks front to back for `camera`: each brick before those it hides, the ranks that own
  // no samples last. Throws std::invalid_argument when the bricks admit no order for this view
  // (possible for a perspective view of bricks that are not a k-d tree).
  std::vector<int> order(const Camera& camera, const VolumeFrame& frame) const;

 private:
  const CallerBrickSpec& spec(int rank) const { return specs_[static_cast<std::size_t>(rank)]; }
  // Front to back given which side of each face plane the rays come from: `before(a, plane)`
  // is +1 when the brick below the plane comes first, -1 when the one above, 0 for either.
  template <class Side>
  std::vector<int> order_by(Side before) const;
  std::vector<CallerBrickSpec> specs_;
};

// The voxels one rank's renderer reads that its caller's array lacks, and which it owes to
// others: made once per layout, the same plan on both ends of every message, so no sizes travel.
class GhostExchange {
 public:
  GhostExchange(const BrickLayout& layout, int rank);

  // Fills `into` (the voxels of layout.stored(rank), of the layout's type) from `mine` (this
  // rank's caller's array, the voxels of layout.given(rank)) and the other ranks' arrays.
  // Collective over `comm` (of layout.size() ranks); reuses its buffers from call to call.
  void fill(Communicator& comm, const void* mine, std::span<std::byte> into);

 private:
  struct Piece {
    int peer;
    Box3 box;
  };
  const BrickLayout* layout_;
  int rank_;
  std::vector<Piece> sends_, receives_;  // by peer, then in plan order
  std::vector<int> send_peers_, receive_peers_;
  std::vector<Bytes> send_buffers_, receive_buffers_;
};

}  // namespace sortlast
