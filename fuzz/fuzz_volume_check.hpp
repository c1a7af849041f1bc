// What every volume a reader accepts must satisfy, checked by the volume fuzz targets.
#pragma once

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "sortlast/volume/volume.hpp"

namespace sortlast::fuzz {

// Aborts unless `v` has valid dimensions, one value per voxel that is finite and inside its value
// range or NaN (the mark of a voxel that was not finite), and as many NaN as it counts.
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
  std::int64_t nan = 0;
  for (const float x : v.voxels) {
    if (std::isnan(x)) ++nan;
    else if (!std::isfinite(x) || x < v.min_value || x > v.max_value) fail("a voxel is infinite or outside the range");
  }
  if (nan != v.nan_voxels + v.infinite_voxels) fail("the NaN voxels differ from the non-finite count");
}

}  // namespace sortlast::fuzz
