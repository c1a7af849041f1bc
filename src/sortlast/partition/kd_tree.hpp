// k-d decomposition of a volume's cells into bricks, and the bricks' visibility order.
//
// Boxes are in continuous voxel coordinates (voxel (i, j, k) sits at (i, j, k)). The renderable
// domain [0, n-1) on each axis is cut at integer planes; a brick owns the half-open box
// [lo, hi) of sample positions, so every sample position of the domain belongs to exactly one
// brick.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "sortlast/volume/volume.hpp"

namespace sortlast {

struct Box3 {
  Dims3 lo{0, 0, 0};
  Dims3 hi{0, 0, 0};  // exclusive; a box with hi <= lo on some axis is empty

  bool empty() const { return hi[0] <= lo[0] || hi[1] <= lo[1] || hi[2] <= lo[2]; }
  friend bool operator==(const Box3&, const Box3&) = default;
};

struct KdNode {
  Box3 box;
  int axis = -1;            // split axis, -1 for a leaf
  std::int64_t split = 0;   // children: [lo, split) and [split, hi) along `axis`
  int low = -1, high = -1;  // child node indices
  int brick = -1;           // leaf: its brick index
};

class KdTree {
 public:
  // Recursive bisection of the cells [0, dims-1) into `count` >= 1 bricks, giving the low child
  // floor(count/2) bricks and a share of the cells proportional to that. Bricks are numbered
  // left to right (low child first). Throws std::invalid_argument when count < 1.
  //
  // Each node splits, among its axes at least half as long as its physically longest (lengths
  // times `spacing`), the one that the frames' rays run along least: `rays_along[a]` is the
  // largest |component a| of their unit directions. A plane that no ray crosses keeps every ray
  // in one brick, so no rank casts, and composites, what another's brick hides. Ties, and
  // rays_along all zero (no views known), go to the longest axis, then to the lower one.
  static KdTree build(const Dims3& dims, int count, const Vec3d& spacing = {1, 1, 1},
                      const Vec3d& rays_along = {0, 0, 0});

  // The bricks (by index, numbered as above), all nodes (root first), and the root node.
  int brick_count() const { return static_cast<int>(bricks_.size()); }
  const Box3& brick(int i) const { return nodes_[static_cast<std::size_t>(bricks_[static_cast<std::size_t>(i)])].box; }
  const std::vector<KdNode>& nodes() const { return nodes_; }
  const KdNode& root() const { return nodes_.front(); }

  // Brick indices front to back for parallel rays travelling along `direction` (voxel
  // coordinates; only the signs of its components matter): at each node the child on the side
  // the rays come from first. Siblings are adjacent in the result.
  std::vector<int> order_for_direction(const Vec3d& direction) const;

  // Brick indices front to back as seen from the point `eye` (voxel coordinates): at each node
  // the child on the eye's side of the split plane first.
  std::vector<int> order_for_eye(const Vec3d& eye) const;

 private:
  int grow(const Box3& box, int count, const Vec3d& spacing, const Vec3d& rays_along);
  std::vector<KdNode> nodes_;
  std::vector<int> bricks_;  // brick index -> node index
};

}  // namespace sortlast
