// What every volume a reader accepts must satisfy, checked by the volume fuzz targets.
#pragma once

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "sortlast/volume/volume.hpp"

namespace sortlast::fuzz {

// Aborts unless `v` has valid dimensions, one finite value per voxel and its value range set.
inline void check_volume(const Volume& v, const char* reader) {
  const auto fail = [&](const char* promise) {
    std::fprintf(stderr, "%s: broken promise: %s\n", reader, promise);
    std::abort();
  };
  for (const std::int64_t d : v.dims)
    if (d < 1 || d > kMaxSide) fail("accepted a dimension that is zero or absurd");
  if (v.voxel_count() > kMaxVoxels) fail("accepted more than kMaxVoxels voxels");
  if (static_cast<std::int64_t>(v.voxels.size()) != v.voxel_count()) fail("voxel count differs from dimensions");
  for (const double s : v.spacing)
    if (!std::isfinite(s) || s <= 0) fail("accepted a spacing that is not a positive size");
  for (const float x : v.voxels)
    if (!std::isfinite(x) || x < v.min_value || x > v.max_value) fail("a voxel is not finite or outside the range");
}

}  // namespace sortlast::fuzz
