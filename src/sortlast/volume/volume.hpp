// A scalar volume on a regular grid: dimensions, voxel spacing and float32 values in the units of
// the file (after any slope/intercept), stored x fastest, then y, then z.
//
// A whole Volume is the serial path (the P = 1 reference, tests, distribute_volume). The renderer's
// ranks never hold one: each keeps only its brick, in the file's compact type (VoxelArray).
//
// Voxel (i, j, k) sits at the continuous voxel coordinate (i, j, k); the renderable domain is
// [0, nx-1] x [0, ny-1] x [0, nz-1], the cells between voxel centres.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "sortlast/volume/voxel_array.hpp"

namespace sortlast {

using Dims3 = std::array<std::int64_t, 3>;
using Vec3d = std::array<double, 3>;

// The largest number of voxels any reader accepts (2^31, 8 GiB as float32), and the largest side.
inline constexpr std::int64_t kMaxVoxels = std::int64_t{1} << 31;
inline constexpr std::int64_t kMaxSide = std::int64_t{1} << 20;

struct Volume {
  Dims3 dims{0, 0, 0};
  Vec3d spacing{1, 1, 1};
  std::vector<float> voxels;  // dims[0] * dims[1] * dims[2] values, x fastest
  float min_value = 0;        // the range of the finite `voxels` (0, 0 when there are none)
  float max_value = 0;
  std::int64_t nan_voxels = 0, infinite_voxels = 0;  // non-finite voxels as read; all are NaN in `voxels`
  std::string source;         // file name or synthetic recipe, for messages
  Vec3d origin{0, 0, 0};      // where voxel (0, 0, 0) lies in the data's coordinates (the file's origin)

  // The number of voxels, the linear index of voxel (x, y, z), and its value (no bounds check).
  std::int64_t voxel_count() const { return dims[0] * dims[1] * dims[2]; }
  std::int64_t index(std::int64_t x, std::int64_t y, std::int64_t z) const {
    return (z * dims[1] + y) * dims[0] + x;
  }
  float at(std::int64_t x, std::int64_t y, std::int64_t z) const {
    return voxels[static_cast<std::size_t>(index(x, y, z))];
  }
};

// Checks that `dims` are each in [1, kMaxSide] with a product of at most kMaxVoxels, and that
// every spacing is finite and in [1e-6, 1e6]; throws std::runtime_error naming `what` otherwise.
void validate_geometry(const Dims3& dims, const Vec3d& spacing, const std::string& what);

// Recomputes volume.min_value and max_value from the finite voxels, counts the NaN and
// infinite voxels into nan_voxels and infinite_voxels, and turns every infinite voxel into NaN
// (what the renderer treats as transparent).
void update_value_range(Volume& volume);

// Running facts about voxel values: the range of the finite ones and the non-finite count.
struct VoxelCensus {
  double min_value = std::numeric_limits<double>::infinity();
  double max_value = -std::numeric_limits<double>::infinity();
  std::int64_t nan_voxels = 0, infinite_voxels = 0;

  // Adds `values` to the census.
  void add(std::span<const float> values);
  // Adds voxels [first, first + count) of `voxels`, as values (scaled).
  void add(const VoxelArray& voxels, std::int64_t first, std::int64_t count);
};

// Turns every infinite value of `values` (of `voxels`, when stored as float) into NaN.
void mask_infinite(std::span<float> values);
void mask_infinite(VoxelArray& voxels);

// "256x256x108" (for messages).
std::string dims_string(const Dims3& dims);

// Parses "N" (a cube) or "XxYxZ"; throws std::runtime_error on anything else or a side < 1.
Dims3 parse_dims(std::string_view text);

}  // namespace sortlast
