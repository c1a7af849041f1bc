#include "sortlast/volume/synthetic.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace sortlast {

namespace {

Volume blank(const Dims3& dims, const std::string& source) {
  validate_geometry(dims, {1, 1, 1}, source);
  Volume v;
  v.dims = dims;
  v.voxels.assign(static_cast<std::size_t>(dims[0] * dims[1] * dims[2]), 0.0f);
  v.source = source;
  return v;
}

}  // namespace

Volume make_cube_frame(const Dims3& dims, std::int64_t thickness) {
  Volume v = blank(dims, "cube:" + dims_string(dims));
  std::array<std::int64_t, 3> lo{}, hi{};
  for (int a = 0; a < 3; ++a) {
    lo[a] = dims[a] / 8;
    hi[a] = dims[a] - dims[a] / 8;  // the frame spans [lo, hi)
  }
  const std::int64_t t = std::max<std::int64_t>(1, thickness);
  // A voxel is on an edge bar when it lies in the frame's box and near the box's faces along at
  // least two axes.
  for (std::int64_t z = 0; z < dims[2]; ++z)
    for (std::int64_t y = 0; y < dims[1]; ++y)
      for (std::int64_t x = 0; x < dims[0]; ++x) {
        const std::int64_t p[3] = {x, y, z};
        int near = 0;
        bool inside = true;
        for (int a = 0; a < 3; ++a) {
          inside &= p[a] >= lo[a] && p[a] < hi[a];
          near += (p[a] < lo[a] + t || p[a] >= hi[a] - t) ? 1 : 0;
        }
        if (inside && near >= 2) v.voxels[static_cast<std::size_t>(v.index(x, y, z))] = 1.0f;
      }
  update_value_range(v);
  return v;
}

Volume make_sphere(const Dims3& dims) {
  Volume v = blank(dims, "sphere:" + dims_string(dims));
  const double r = 0.4 * static_cast<double>(std::min({dims[0], dims[1], dims[2]}) - 1);
  for (std::int64_t z = 0; z < dims[2]; ++z)
    for (std::int64_t y = 0; y < dims[1]; ++y)
      for (std::int64_t x = 0; x < dims[0]; ++x) {
        const double dx = static_cast<double>(x) - 0.5 * static_cast<double>(dims[0] - 1);
        const double dy = static_cast<double>(y) - 0.5 * static_cast<double>(dims[1] - 1);
        const double dz = static_cast<double>(z) - 0.5 * static_cast<double>(dims[2] - 1);
        const double d = std::sqrt(dx * dx + dy * dy + dz * dz);
        const double value = std::clamp((r - d) / 2.0 + 0.5, 0.0, 1.0);
        v.voxels[static_cast<std::size_t>(v.index(x, y, z))] = static_cast<float>(value);
      }
  update_value_range(v);
  return v;
}

Volume make_marschner_lobb(const Dims3& dims) {
  Volume v = blank(dims, "marschner-lobb:" + dims_string(dims));
  constexpr double fm = 6.0, alpha = 0.25, pi = std::numbers::pi;
  const auto coord = [](std::int64_t i, std::int64_t n) {
    return n > 1 ? -1.0 + 2.0 * static_cast<double>(i) / static_cast<double>(n - 1) : 0.0;
  };
  for (std::int64_t k = 0; k < dims[2]; ++k)
    for (std::int64_t j = 0; j < dims[1]; ++j)
      for (std::int64_t i = 0; i < dims[0]; ++i) {
        const double x = coord(i, dims[0]), y = coord(j, dims[1]), z = coord(k, dims[2]);
        const double rho = std::cos(2 * pi * fm * std::cos(pi * std::sqrt(x * x + y * y) / 2));
        const double value = (1 - std::sin(pi * z / 2) + alpha * (1 + rho)) / (2 * (1 + alpha));
        v.voxels[static_cast<std::size_t>(v.index(i, j, k))] = static_cast<float>(value);
      }
  update_value_range(v);
  return v;
}

Volume make_constant(const Dims3& dims, float value) {
  Volume v = blank(dims, "constant:" + dims_string(dims));
  std::fill(v.voxels.begin(), v.voxels.end(), value);
  update_value_range(v);
  return v;
}

}  // namespace sortlast
