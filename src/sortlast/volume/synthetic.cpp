#include "sortlast/volume/synthetic.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace sortlast {

namespace {

// The value of voxel (x, y, z) of the cube frame: on an edge bar when it lies in the frame's box
// and near the box's faces along at least two axes.
struct CubeFrame {
  std::array<std::int64_t, 3> lo{}, hi{};  // the frame spans [lo, hi)
  std::int64_t t = 1;
  CubeFrame(const Dims3& dims, std::int64_t thickness) : t(std::max<std::int64_t>(1, thickness)) {
    for (int a = 0; a < 3; ++a) {
      lo[a] = dims[a] / 8;
      hi[a] = dims[a] - dims[a] / 8;
    }
  }
  float operator()(std::int64_t x, std::int64_t y, std::int64_t z) const {
    const std::int64_t p[3] = {x, y, z};
    int near = 0;
    bool inside = true;
    for (int a = 0; a < 3; ++a) {
      inside &= p[a] >= lo[a] && p[a] < hi[a];
      near += (p[a] < lo[a] + t || p[a] >= hi[a] - t) ? 1 : 0;
    }
    return inside && near >= 2 ? 1.0f : 0.0f;
  }
};

// A solid ball of radius 0.4 * the smallest side, value 1 inside falling to 0 over ~2 voxels.
struct Sphere {
  Dims3 dims;
  double r;
  explicit Sphere(const Dims3& d) : dims(d), r(0.4 * static_cast<double>(std::min({d[0], d[1], d[2]}) - 1)) {}
  float operator()(std::int64_t x, std::int64_t y, std::int64_t z) const {
    const double dx = static_cast<double>(x) - 0.5 * static_cast<double>(dims[0] - 1);
    const double dy = static_cast<double>(y) - 0.5 * static_cast<double>(dims[1] - 1);
    const double dz = static_cast<double>(z) - 0.5 * static_cast<double>(dims[2] - 1);
    const double d = std::sqrt(dx * dx + dy * dy + dz * dz);
    return static_cast<float>(std::clamp((r - d) / 2.0 + 0.5, 0.0, 1.0));
  }
};

// The Marschner-Lobb signal (f_M = 6, alpha = 0.25) on [-1, 1]^3, in [0, 1]. Its radial term
// depends on (x, y) only and its axial term on z only, so a box computes each once.
double ml_coord(std::int64_t i, std::int64_t n) {
  return n > 1 ? -1.0 + 2.0 * static_cast<double>(i) / static_cast<double>(n - 1) : 0.0;
}

void fill_marschner_lobb(const Dims3& dims, const Dims3& lo, const Dims3& size, float* out) {
  constexpr double fm = 6.0, alpha = 0.25, pi = std::numbers::pi;
  std::vector<double> rho(static_cast<std::size_t>(size[0] * size[1]));
  for (std::int64_t j = 0; j < size[1]; ++j)
    for (std::int64_t i = 0; i < size[0]; ++i) {
      const double x = ml_coord(lo[0] + i, dims[0]), y = ml_coord(lo[1] + j, dims[1]);
      rho[static_cast<std::size_t>(j * size[0] + i)] = std::cos(2 * pi * fm * std::cos(pi * std::sqrt(x * x + y * y) / 2));
    }
  for (std::int64_t k = 0; k < size[2]; ++k) {
    const double z = ml_coord(lo[2] + k, dims[2]);
    const double axial = 1 - std::sin(pi * z / 2);
    for (const double r : rho) *out++ = static_cast<float>((axial + alpha * (1 + r)) / (2 * (1 + alpha)));
  }
}

template <class F>
void fill_box(const F& value, const Dims3& lo, const Dims3& size, float* out) {
  for (std::int64_t z = lo[2]; z < lo[2] + size[2]; ++z)
    for (std::int64_t y = lo[1]; y < lo[1] + size[1]; ++y)
      for (std::int64_t x = lo[0]; x < lo[0] + size[0]; ++x) *out++ = value(x, y, z);
}

}  // namespace

std::string synthetic_source(const SyntheticSpec& spec) {
  const char* name = spec.kind == SyntheticKind::cube ? "cube" : spec.kind == SyntheticKind::sphere ? "sphere" : "marschner-lobb";
  return std::string(name) + ":" + dims_string(spec.dims);
}

std::vector<float> synthetic_box(const SyntheticSpec& spec, const Dims3& lo, const Dims3& size) {
  std::vector<float> out(static_cast<std::size_t>(std::max<std::int64_t>(0, size[0] * size[1] * size[2])));
  if (out.empty()) return out;
  switch (spec.kind) {
    case SyntheticKind::cube: fill_box(CubeFrame(spec.dims, spec.thickness), lo, size, out.data()); break;
    case SyntheticKind::sphere: fill_box(Sphere(spec.dims), lo, size, out.data()); break;
    case SyntheticKind::marschner_lobb: fill_marschner_lobb(spec.dims, lo, size, out.data()); break;
  }
  return out;
}

Volume make_synthetic(const SyntheticSpec& spec) {
  const std::string source = synthetic_source(spec);
  validate_geometry(spec.dims, {1, 1, 1}, source);
  Volume v;
  v.dims = spec.dims;
  v.source = source;
  v.voxels = synthetic_box(spec, {0, 0, 0}, spec.dims);
  update_value_range(v);
  return v;
}

Volume make_cube_frame(const Dims3& dims, std::int64_t thickness) {
  return make_synthetic({SyntheticKind::cube, dims, thickness});
}

Volume make_sphere(const Dims3& dims) { return make_synthetic({SyntheticKind::sphere, dims, 4}); }

Volume make_marschner_lobb(const Dims3& dims) { return make_synthetic({SyntheticKind::marschner_lobb, dims, 4}); }

Volume make_constant(const Dims3& dims, float value) {
  validate_geometry(dims, {1, 1, 1}, "constant:" + dims_string(dims));
  Volume v;
  v.dims = dims;
  v.source = "constant:" + dims_string(dims);
  v.voxels.assign(static_cast<std::size_t>(dims[0] * dims[1] * dims[2]), value);
  update_value_range(v);
  return v;
}

}  // namespace sortlast
