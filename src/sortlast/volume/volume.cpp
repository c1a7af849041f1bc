#include "sortlast/volume/volume.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <stdexcept>

namespace sortlast {

void validate_geometry(const Dims3& dims, const Vec3d& spacing, const std::string& what) {
  std::int64_t total = 1;
  for (int a = 0; a < 3; ++a) {
    if (dims[a] < 1 || dims[a] > kMaxSide)
      throw std::runtime_error(what + ": dimensions " + dims_string(dims) + " are zero or absurd");
    total *= dims[a];  // each factor <= 2^20, so no overflow
    if (total > kMaxVoxels)
      throw std::runtime_error(what + ": dimensions " + dims_string(dims) + " exceed " +
                               std::to_string(kMaxVoxels) + " voxels");
  }
  for (int a = 0; a < 3; ++a) {
    if (!std::isfinite(spacing[a]) || spacing[a] < 1e-6 || spacing[a] > 1e6)
      throw std::runtime_error(what + ": voxel spacing " + std::to_string(spacing[a]) +
                               " is not a positive size in [1e-6, 1e6]");
  }
}

void update_value_range(Volume& volume) {
  if (volume.voxels.empty()) {
    volume.min_value = volume.max_value = 0;
    return;
  }
  const auto [lo, hi] = std::minmax_element(volume.voxels.begin(), volume.voxels.end());
  volume.min_value = *lo;
  volume.max_value = *hi;
}

std::string dims_string(const Dims3& dims) {
  return std::to_string(dims[0]) + "x" + std::to_string(dims[1]) + "x" + std::to_string(dims[2]);
}

Dims3 parse_dims(std::string_view text) {
  Dims3 dims{0, 0, 0};
  const char* p = text.data();
  const char* end = text.data() + text.size();
  int n = 0;
  while (n < 3) {
    std::int64_t v = 0;
    auto [q, ec] = std::from_chars(p, end, v);
    if (ec != std::errc{} || v < 1) break;
    dims[n++] = v;
    p = q;
    if (p == end) break;
    if (*p != 'x' || n == 3) { n = -1; break; }
    ++p;
  }
  if (n == 1 && p == end) return {dims[0], dims[0], dims[0]};
  if (n == 3 && p == end) return dims;
  throw std::runtime_error("bad dimensions \"" + std::string(text) + "\": expected N or XxYxZ");
}

}  // namespace sortlast
