// The caller's brick layouts without MPI: box arithmetic, the checks of a layout and the
// visibility order of its bricks.
#include <gtest/gtest.h>

#include <algorithm>

#include "sortlast/pipeline/brick_layout.hpp"

namespace sortlast {
namespace {

CallerBrickSpec spec(const Box3& voxels, Dims3 dims = {8, 8, 8}) {
  CallerBrickSpec s;
  s.dims = dims;
  s.voxels = voxels;
  return s;
}

TEST(BoxMinus, LeavesTheShellAroundTheCut) {
  const Box3 box{{0, 0, 0}, {4, 4, 4}}, cut{{1, 1, 1}, {3, 3, 3}};
  const std::vector<Box3> parts = box_minus(box, cut);
  std::int64_t total = 0;
  for (const Box3& p : parts) {
    EXPECT_TRUE(intersection(p, cut).empty());
    total += box_voxels(p);
  }
  EXPECT_EQ(total, 64 - 8);
  for (std::size_t i = 0; i < parts.size(); ++i)
    for (std::size_t j = 0; j < i; ++j) EXPECT_TRUE(intersection(parts[i], parts[j]).empty());
  EXPECT_EQ(box_minus(box, box).size(), 0u);
  EXPECT_EQ(box_minus(box, Box3{{5, 5, 5}, {6, 6, 6}}).size(), 1u);
}

TEST(BrickLayout, SamplesTileTheCells) {
  const BrickLayout layout = BrickLayout::check({spec({{0, 0, 0}, {8, 8, 3}}), spec({{0, 0, 3}, {8, 8, 8}})});
  EXPECT_EQ(layout.samples(0), (Box3{{0, 0, 0}, {7, 7, 3}}));
  EXPECT_EQ(layout.samples(1), (Box3{{0, 0, 3}, {7, 7, 7}}));
  EXPECT_EQ(layout.stored(0), (Box3{{0, 0, 0}, {8, 8, 5}}));
  EXPECT_EQ(layout.stored(1), (Box3{{0, 0, 2}, {8, 8, 8}}));
}

TEST(BrickLayout, AOneVoxelLayerOwnsNoSamples) {
  const BrickLayout layout = BrickLayout::check({spec({{0, 0, 0}, {8, 8, 7}}), spec({{0, 0, 7}, {8, 8, 8}})});
  EXPECT_TRUE(layout.samples(1).empty());
  EXPECT_TRUE(layout.stored(1).empty());
}

TEST(BrickLayout, RefusesOverlapsHolesAndBoxesOutside) {
  const auto message = [](std::vector<CallerBrickSpec> specs) {
    try {
      (void)BrickLayout::check(std::move(specs));
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message({spec({{0, 0, 0}, {8, 8, 5}}), spec({{0, 0, 4}, {8, 8, 8}})}).find("overlap"), std::string::npos);
  EXPECT_NE(message({spec({{0, 0, 0}, {8, 8, 4}}), spec({{0, 0, 5}, {8, 8, 8}})}).find("hole"), std::string::npos);
  EXPECT_NE(message({spec({{0, 0, 0}, {8, 8, 4}}), spec({{0, 0, 4}, {8, 8, 9}})}).find("outside"), std::string::npos);
  EXPECT_NE(message({spec({{0, 0, 0}, {8, 8, 8}}), spec({{0, 0, 0}, {8, 8, 8}}, {8, 8, 9})}).find("global dimensions"),
            std::string::npos);
}

TEST(BrickLayout, OrdersAGridFrontToBack) {
  // A 2x2x2 grid of 4^3 blocks: along +x +y +z the block at the origin comes first, the far one last.
  std::vector<CallerBrickSpec> specs;
  for (int r = 0; r < 8; ++r) {
    const std::int64_t x = r & 1, y = r >> 1 & 1, z = r >> 2 & 1;
    specs.push_back(spec({{4 * x, 4 * y, 4 * z}, {4 * x + 4, 4 * y + 4, 4 * z + 4}}));
  }
  const BrickLayout layout = BrickLayout::check(specs);
  Camera camera;
  camera.forward = normalize(Vec3d{1, 2, 3});
  const std::vector<int> order = layout.order(camera, VolumeFrame{{8, 8, 8}, {1, 1, 1}});
  ASSERT_EQ(order.size(), 8u);
  EXPECT_EQ(order.front(), 0);
  EXPECT_EQ(order.back(), 7);
  const auto position = [&](int r) { return std::find(order.begin(), order.end(), r) - order.begin(); };
  for (int r = 0; r < 8; ++r)
    for (int a = 0; a < 3; ++a)
      if (!(r >> a & 1)) {
        EXPECT_LT(position(r), position(r | 1 << a));
      }
}

}  // namespace
}  // namespace sortlast
