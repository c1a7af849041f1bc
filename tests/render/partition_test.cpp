// The k-d decomposition: bricks tile the domain, siblings stay adjacent in every visibility
// order, and stored voxels cover what interpolation needs.
#include <gtest/gtest.h>

#include <random>
#include <set>
#include <vector>

#include "sortlast/partition/brick.hpp"
#include "sortlast/partition/kd_tree.hpp"
#include "sortlast/render/camera.hpp"
#include "sortlast/volume/synthetic.hpp"

namespace sortlast {
namespace {

std::int64_t box_volume(const Box3& b) {
  return b.empty() ? 0 : (b.hi[0] - b.lo[0]) * (b.hi[1] - b.lo[1]) * (b.hi[2] - b.lo[2]);
}

TEST(KdTree, BricksTileTheDomainForAnyCount) {
  const Dims3 dims{33, 20, 17};
  for (int count = 1; count <= 20; ++count) {
    const KdTree tree = KdTree::build(dims, count, {1, 1, 2});
    ASSERT_EQ(tree.brick_count(), count);
    std::int64_t total = 0;
    for (int b = 0; b < count; ++b) {
      total += box_volume(tree.brick(b));
      for (int c = 0; c < b; ++c) {
        Box3 overlap;
        for (int a = 0; a < 3; ++a) {
          overlap.lo[a] = std::max(tree.brick(b).lo[a], tree.brick(c).lo[a]);
          overlap.hi[a] = std::min(tree.brick(b).hi[a], tree.brick(c).hi[a]);
        }
        EXPECT_EQ(box_volume(overlap), 0) << "bricks " << b << " and " << c << " overlap, count " << count;
      }
    }
    EXPECT_EQ(total, 32 * 19 * 16) << "count " << count;
  }
}

TEST(KdTree, SplitsTheLongestAxisProportionally) {
  const KdTree tree = KdTree::build({101, 11, 11}, 3);
  EXPECT_EQ(tree.root().axis, 0);
  EXPECT_EQ(tree.brick(0).hi[0], 33);  // one third of 100 cells, rounded
  const KdTree physical = KdTree::build({101, 11, 11}, 2, {0.01, 1, 1});
  EXPECT_NE(physical.root().axis, 0);  // x is the shortest in world units
}

TEST(KdTree, CutsThePlanesTheRaysCrossLeast) {
  // A head-like volume (x and y longest, z at two thirds): with no views, the longest axis.
  const Dims3 dims{61, 61, 41};
  EXPECT_EQ(KdTree::build(dims, 2).root().axis, 0);
  // An orbit about z at elevation 0 (rays_along from camera.hpp): rays never cross a z plane.
  const KdTree orbit = KdTree::build(dims, 2, {1, 1, 1}, rays_along(std::vector<ViewSpec>{{0, 0}, {90, 0}, {45, 0}}));
  EXPECT_EQ(orbit.root().axis, 2);
  EXPECT_EQ(orbit.brick(0).hi[2], 20);
  // One view along -y: x and z are both uncrossed; the longer, x.
  EXPECT_EQ(KdTree::build(dims, 2, {1, 1, 1}, rays_along(std::vector<ViewSpec>{{0, 0}})).root().axis, 0);
  // Looking down z: z is the one axis the rays run along, so x.
  EXPECT_EQ(KdTree::build(dims, 2, {1, 1, 1}, rays_along(std::vector<ViewSpec>{{0, 90}})).root().axis, 0);
  // An axis under half the longest is never cut, so bricks do not become thin slabs: after the
  // first z cut the halves are 60 x 60 x 20, and the next cuts go along x and y.
  const KdTree four = KdTree::build(dims, 4, {1, 1, 1}, {1, 1, 0});
  EXPECT_EQ(four.root().axis, 2);
  for (const int child : {four.root().low, four.root().high})
    EXPECT_EQ(four.nodes()[static_cast<std::size_t>(child)].axis, 0);
  const KdTree flat = KdTree::build({61, 61, 21}, 2, {1, 1, 1}, {1, 1, 0});
  EXPECT_EQ(flat.root().axis, 0);  // z spans 20 cells, under half of 60
}

// Every node's bricks occupy consecutive positions in the order.
void expect_siblings_adjacent(const KdTree& tree, const std::vector<int>& order) {
  std::vector<int> position(order.size());
  for (std::size_t i = 0; i < order.size(); ++i) position[static_cast<std::size_t>(order[i])] = static_cast<int>(i);
  std::vector<std::vector<int>> below(tree.nodes().size());
  for (int n = static_cast<int>(tree.nodes().size()) - 1; n >= 0; --n) {
    const KdNode& node = tree.nodes()[static_cast<std::size_t>(n)];
    auto& mine = below[static_cast<std::size_t>(n)];
    if (node.axis < 0) {
      mine.push_back(position[static_cast<std::size_t>(node.brick)]);
    } else {
      for (int child : {node.low, node.high})
        for (int p : below[static_cast<std::size_t>(child)]) mine.push_back(p);
    }
    const auto [lo, hi] = std::minmax_element(mine.begin(), mine.end());
    EXPECT_EQ(*hi - *lo + 1, static_cast<int>(mine.size())) << "node " << n << " is split in the order";
  }
}

TEST(KdTree, OrdersArePermutationsWithAdjacentSiblings) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int count : {1, 2, 3, 5, 8, 13, 16}) {
    const KdTree tree = KdTree::build({40, 30, 20}, count);
    for (int trial = 0; trial < 10; ++trial) {
      for (const auto& order : {tree.order_for_direction({u(rng), u(rng), u(rng)}),
                                tree.order_for_eye({60 * u(rng), 60 * u(rng), 60 * u(rng)})}) {
        ASSERT_EQ(order.size(), static_cast<std::size_t>(count));
        EXPECT_EQ(std::set<int>(order.begin(), order.end()).size(), static_cast<std::size_t>(count));
        expect_siblings_adjacent(tree, order);
      }
    }
  }
}

TEST(KdTree, OrderFollowsTheViewAlongAnAxis) {
  const KdTree tree = KdTree::build({65, 9, 9}, 4);  // four slabs along x
  EXPECT_EQ(tree.order_for_direction({1, 0, 0}), (std::vector<int>{0, 1, 2, 3}));
  EXPECT_EQ(tree.order_for_direction({-1, 0, 0}), (std::vector<int>{3, 2, 1, 0}));
  EXPECT_EQ(tree.order_for_eye({-10, 4, 4}), (std::vector<int>{0, 1, 2, 3}));
  EXPECT_EQ(tree.order_for_eye({40, 4, 4}), (std::vector<int>{2, 3, 1, 0}));  // inside brick 2
}

TEST(Bricks, StoreGhostVoxelsAroundTheOwnedBox) {
  const Volume v = make_marschner_lobb({20, 16, 12});
  const KdTree tree = KdTree::build(v.dims, 4);
  for (int b = 0; b < 4; ++b) {
    const Brick brick = extract_brick(v, tree.brick(b));
    for (int a = 0; a < 3; ++a) {
      EXPECT_EQ(brick.origin[a], std::max<std::int64_t>(0, brick.owned.lo[a] - 1));
      EXPECT_EQ(brick.origin[a] + brick.dims[a], std::min(v.dims[a], brick.owned.hi[a] + 2));
    }
    // A stored voxel equals the volume's.
    const Dims3 last{brick.dims[0] - 1, brick.dims[1] - 1, brick.dims[2] - 1};
    EXPECT_EQ(brick.voxels.value(brick.voxels.size() - 1), v.at(brick.origin[0] + last[0], brick.origin[1] + last[1], brick.origin[2] + last[2]));
  }
}

}  // namespace
}  // namespace sortlast
