#include "sortlast/volume/volume.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <type_traits>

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

void VoxelCensus::add(std::span<const float> values) {
  double lo = min_value, hi = max_value;
  std::int64_t nan = 0, inf = 0;
  for (const float v : values) {
    if (std::isnan(v)) ++nan;
    else if (std::isinf(v)) ++inf;
    else {
      lo = std::min(lo, static_cast<double>(v));
      hi = std::max(hi, static_cast<double>(v));
    }
  }
  min_value = lo;
  max_value = hi;
  nan_voxels += nan;
  infinite_voxels += inf;
}

void VoxelCensus::add(const VoxelArray& voxels, std::int64_t first, std::int64_t count) {
  voxels.visit([&](auto all) {
    const auto part = all.subspan(static_cast<std::size_t>(first), static_cast<std::size_t>(count));
    using T = std::remove_const_t<typename decltype(part)::element_type>;
    if constexpr (std::is_same_v<T, float>) {
      add(part);
    } else if (!part.empty()) {
      // Integers are finite, and scaling is monotonic: the range's ends are the scaled extremes.
      const auto [lo, hi] = std::minmax_element(part.begin(), part.end());
      const float a = voxels.value(first + (lo - part.begin())), b = voxels.value(first + (hi - part.begin()));
      min_value = std::min(min_value, static_cast<double>(std::min(a, b)));
      max_value = std::max(max_value, static_cast<double>(std::max(a, b)));
    }
  });
}

void mask_infinite(VoxelArray& voxels) {
  voxels.visit([](auto values) {
    if constexpr (std::is_same_v<typename decltype(values)::element_type, float>) mask_infinite(values);
  });
}

void mask_infinite(std::span<float> values) {
  for (float& v : values)
    if (std::isinf(v)) v = std::numeric_limits<float>::quiet_NaN();
}

void update_value_range(Volume& volume) {
  VoxelCensus census;
  census.add(volume.voxels);
  mask_infinite(volume.voxels);
  const bool any = census.min_value <= census.max_value;
  volume.min_value = any ? static_cast<float>(census.min_value) : 0.0f;
  volume.max_value = any ? static_cast<float>(census.max_value) : 0.0f;
  volume.nan_voxels = census.nan_voxels;
  volume.infinite_voxels = census.infinite_voxels;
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
