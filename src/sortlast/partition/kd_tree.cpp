#include "sortlast/partition/kd_tree.hpp"

#include <algorithm>
#include <stdexcept>

namespace sortlast {

KdTree KdTree::build(const Dims3& dims, int count, const Vec3d& spacing, const Vec3d& rays_along) {
  if (count < 1) throw std::invalid_argument("k-d tree needs at least one brick");
  KdTree tree;
  Box3 all;
  for (int a = 0; a < 3; ++a) all.hi[a] = std::max<std::int64_t>(0, dims[a] - 1);
  tree.nodes_.reserve(static_cast<std::size_t>(2 * count));
  tree.grow(all, count, spacing, rays_along);
  return tree;
}

int KdTree::grow(const Box3& box, int count, const Vec3d& spacing, const Vec3d& rays_along) {
  const int index = static_cast<int>(nodes_.size());
  nodes_.push_back(KdNode{box});
  if (count == 1) {
    nodes_[static_cast<std::size_t>(index)].brick = static_cast<int>(bricks_.size());
    bricks_.push_back(index);
    return index;
  }
  double length[3], longest = 0;
  for (int a = 0; a < 3; ++a) {
    length[a] = static_cast<double>(box.hi[a] - box.lo[a]) * spacing[a];
    longest = std::max(longest, length[a]);
  }
  int axis = -1;
  for (int a = 0; a < 3; ++a) {
    if (length[a] < 0.5 * longest) continue;
    if (axis < 0 || rays_along[a] < rays_along[axis] - 1e-9 ||
        (rays_along[a] <= rays_along[axis] + 1e-9 && length[a] > length[axis]))
      axis = a;
  }
  const int low_count = count / 2;
  const std::int64_t len = std::max<std::int64_t>(0, box.hi[axis] - box.lo[axis]);
  // Round to the nearest plane: cells shared in proportion to the bricks each side gets.
  const std::int64_t split = box.lo[axis] + (2 * len * low_count + count) / (2 * count);
  Box3 low = box, high = box;
  low.hi[axis] = split;
  high.lo[axis] = split;
  const int l = grow(low, low_count, spacing, rays_along);
  const int h = grow(high, count - low_count, spacing, rays_along);
  KdNode& node = nodes_[static_cast<std::size_t>(index)];
  node.axis = axis;
  node.split = split;
  node.low = l;
  node.high = h;
  return index;
}

namespace {

template <class LowFirst>
void walk(const std::vector<KdNode>& nodes, int index, LowFirst&& low_first, std::vector<int>& out) {
  const KdNode& n = nodes[static_cast<std::size_t>(index)];
  if (n.axis < 0) {
    out.push_back(n.brick);
    return;
  }
  const bool lf = low_first(n);
  walk(nodes, lf ? n.low : n.high, low_first, out);
  walk(nodes, lf ? n.high : n.low, low_first, out);
}

}  // namespace

std::vector<int> KdTree::order_for_direction(const Vec3d& direction) const {
  std::vector<int> out;
  out.reserve(bricks_.size());
  // Rays travelling towards +axis meet the low side first; rays parallel to the plane never
  // cross it, so either order is right.
  walk(nodes_, 0, [&](const KdNode& n) { return direction[n.axis] >= 0; }, out);
  return out;
}

std::vector<int> KdTree::order_for_eye(const Vec3d& eye) const {
  std::vector<int> out;
  out.reserve(bricks_.size());
  walk(nodes_, 0, [&](const KdNode& n) { return eye[n.axis] < static_cast<double>(n.split); }, out);
  return out;
}

}  // namespace sortlast
