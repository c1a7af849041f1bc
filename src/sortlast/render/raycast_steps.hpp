// The steps a ray takes through a brick, shared by the scalar renderer (raycast.cpp, the oracle)
// and the SIMD one (raycast_simd.cpp): the transfer table, the empty-space blocks, the
// lighting, the ray's interval of owned lattice samples and the block skipper. Internal to the
// render library.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <type_traits>
#include <vector>

#include "sortlast/render/raycast.hpp"

namespace sortlast::raycast {
// One entry of the transfer table: everything a sample looks up, in one 16-byte load.
struct TableEntry {
  float alpha = 0;    // opacity of one full step
  float kappa = 0;    // extinction per world unit (for a shorter final step)
  float r = 0, g = 0, b = 0;  // unpremultiplied colour
};

// The transfer function sampled over the volume's value range [lo, hi], opacities corrected for
// the step `dt`, and looked up by stored voxel values: index() maps a stored value v to the entry
// of the value v * slope + intercept. A normalized transfer function spans `range` when given,
// else [lo, hi].
struct Table {
  float vmin = 0, scale = 0;
  int last = 0;
  std::vector<float> alpha;     // opacity of one full step
  std::vector<float> kappa;     // extinction per world unit (for a shorter final step)
  std::vector<float> rgb;       // unpremultiplied colour, 3 per entry
  std::vector<float> unit_alpha;  // the transfer function's opacity (per opacity unit)

  Table(const TransferFunction& tf, const VolumeInfo& info, double dt, double unit, int entries,
        const VoxelScaling& scaling, const std::optional<std::array<double, 2>>& range = std::nullopt) {
    const double lo = info.min_value, hi = info.max_value;
    const double span_lo = range ? (*range)[0] : lo, span_hi = range ? (*range)[1] : hi;
    const int n = hi > lo ? entries : 1;
    last = n - 1;
    // In stored units: (v - vmin) * scale is (v * slope + intercept - lo) * (n - 1) / (hi - lo).
    vmin = scaling.identity() ? info.min_value : static_cast<float>((lo - scaling.intercept) / scaling.slope);
    scale = hi > lo ? static_cast<float>((n - 1) / (hi - lo) * scaling.slope) : 0.0f;
    alpha.resize(static_cast<std::size_t>(n));
    kappa.resize(static_cast<std::size_t>(n));
    rgb.resize(3 * static_cast<std::size_t>(n));
    unit_alpha.resize(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) {
      const double v = n > 1 ? lo + (hi - lo) * i / (n - 1) : lo;
      const auto c = tf.evaluate(v, span_lo, span_hi);
      const double a = std::clamp(c[3], 0.0, 1.0);
      const double k = a >= 1.0 ? 1e30 : -std::log1p(-a) / unit;
      const auto s = static_cast<std::size_t>(i);
      unit_alpha[s] = static_cast<float>(a);
      kappa[s] = static_cast<float>(std::min(k, 1e30));
      alpha[s] = static_cast<float>(-std::expm1(-k * dt));
      for (int ch = 0; ch < 3; ++ch) rgb[3 * s + static_cast<std::size_t>(ch)] = static_cast<float>(c[static_cast<std::size_t>(ch)]);
    }
    index_opacity();
    lookup.resize(static_cast<std::size_t>(n));
    for (std::size_t i = 0; i < lookup.size(); ++i)
      lookup[i] = TableEntry{alpha[i], kappa[i], rgb[3 * i], rgb[3 * i + 1], rgb[3 * i + 2]};
    opacity_rgb.resize(4 * lookup.size());
    for (std::size_t i = 0; i < lookup.size(); ++i) {
      opacity_rgb[4 * i] = alpha[i];
      for (std::size_t ch = 0; ch < 3; ++ch) opacity_rgb[4 * i + 1 + ch] = rgb[3 * i + ch];
    }
  }
  std::vector<TableEntry> lookup;  // the entries packed for the ray loop
  std::vector<float> opacity_rgb;  // alpha, r, g, b per entry: two 8-byte pairs for SIMD gathers

  // next_opaque[i]: the first entry >= i with a non-zero opacity (n when none).
  std::vector<int> next_opaque;
  void index_opacity() {
    const int n = last + 1;
    next_opaque.assign(static_cast<std::size_t>(n) + 1, n);
    for (int i = n - 1; i >= 0; --i)
      next_opaque[static_cast<std::size_t>(i)] = alpha[static_cast<std::size_t>(i)] > 0.0f ? i : next_opaque[static_cast<std::size_t>(i) + 1];
  }
  // True when every stored value in [lo, hi] maps to opacity 0 (one entry of slack each way for
  // the rounding of interpolation; a negative slope maps lo to the higher entry).
  bool transparent(float lo, float hi) const {
    const int i = index(lo), j = index(hi);
    const int a = std::max(0, std::min(i, j) - 1), b = std::min(last, std::max(i, j) + 1);
    return next_opaque[static_cast<std::size_t>(a)] > b;
  }

  int index(float v) const {
    const float f = (v - vmin) * scale + 0.5f;
    if (!(f > 0.0f)) return 0;
    const int i = static_cast<int>(std::min(f, static_cast<float>(last)));
    return i;
  }
};

// vox[a] - vox[b] as a float. For 8- and 16-bit integers the difference is taken in int, one
// conversion instead of two, and is exact either way.
template <StoredVoxel T>
inline float difference(const T* vox, std::int64_t a, std::int64_t b) {
  if constexpr (std::is_floating_point_v<T>) return vox[a] - vox[b];
  else return static_cast<float>(static_cast<int>(vox[a]) - static_cast<int>(vox[b]));
}

// One stored voxel's gradient component along one axis (voxel units): a central difference,
// one-sided at the volume's faces. The rule depends on the global voxel index only, so every
// brick computes the same gradient at a shared voxel. `i` indexes the stored voxels, `local` is
// the voxel's stored coordinate on the axis, `global` its volume coordinate.
template <StoredVoxel T>
inline float axis_gradient(const T* vox, std::int64_t i, std::int64_t stride, std::int64_t local,
                           std::int64_t global, std::int64_t stored, std::int64_t volume_dim) {
  const bool has_lo = local > 0, has_hi = local + 1 < stored;
  if (global > 0 && global + 1 < volume_dim && has_lo && has_hi) return 0.5f * difference(vox, i + stride, i - stride);
  if (has_hi && (global == 0 || !has_lo)) return difference(vox, i + stride, i);
  if (has_lo) return difference(vox, i, i - stride);
  return 0.0f;
}


// Every stored voxel with its gradient (axis_gradient on each axis), made once per brick for the
// SIMD renderer's shaded samples: one 8-byte record a voxel, so that a cell's two voxels along x
// and their gradients are 16 contiguous bytes, one load a row of the cell instead of 24 further
// voxels for central differences and a gather a corner. A record holds, as 16-bit fields from
// the low bits up (little-endian): the voxel (its own bits for 16-bit types, sign- or
// zero-extended for 8-bit ones), then twice its gradient along x, y and z, which are integers
// for integer voxels. Made only where that is exact: integer voxels whose values span at most
// 16383 (twice a one-sided difference then fits in an int16), up to kMaxBytes; otherwise
// `records` stays empty and the gradients are computed per sample. Either way the gradients are
// the same numbers, and so is the image.
struct VoxelRecords {
  static constexpr std::int64_t kMaxBytes = std::int64_t{2} << 30;
  std::vector<std::uint64_t> records;

  VoxelRecords() = default;
  VoxelRecords(const Brick& b, const Dims3& volume_dims) {
    if (b.voxel_count() * 8 > kMaxBytes) return;
    b.voxels.visit([&](auto voxels) {
      using T = std::remove_const_t<typename decltype(voxels)::element_type>;
      if constexpr (std::is_integral_v<T>) build(b, voxels.data(), volume_dims);
    });
  }

  bool empty() const { return records.empty(); }
  std::int64_t bytes() const { return static_cast<std::int64_t>(records.size() * sizeof(std::uint64_t)); }

  template <StoredVoxel T>
  void build(const Brick& b, const T* vox, const Dims3& volume_dims) {
    const std::int64_t n = b.voxel_count();
    if (n == 0) return;
    const auto [lo, hi] = std::minmax_element(vox, vox + n);
    if (static_cast<std::int64_t>(*hi) - static_cast<std::int64_t>(*lo) > 16383) return;
    records.resize(static_cast<std::size_t>(n));
    const std::int64_t stride[3] = {1, b.dims[0], b.dims[0] * b.dims[1]};
    std::int64_t i = 0;
    for (std::int64_t z = 0; z < b.dims[2]; ++z)
      for (std::int64_t y = 0; y < b.dims[1]; ++y)
        for (std::int64_t x = 0; x < b.dims[0]; ++x, ++i) {
          const std::int64_t local[3] = {x, y, z};
          std::uint64_t r = static_cast<std::uint16_t>(static_cast<std::int32_t>(vox[i]));
          for (int a = 0; a < 3; ++a) {
            const float g = axis_gradient(vox, i, stride[a], local[a], b.origin[a] + local[a], b.dims[a], volume_dims[a]);
            r |= static_cast<std::uint64_t>(static_cast<std::uint16_t>(static_cast<std::int16_t>(2.0f * g))) << (16 * (a + 1));
          }
          records[static_cast<std::size_t>(i)] = r;
        }
  }
};

// Empty-space skipping: the owned cells in blocks of kBlock^3, each flagged when every value
// interpolation can produce inside it maps to opacity 0. Skipping the samples of such a block
// leaves the image exactly as it was, since they would add nothing.
constexpr std::int64_t kBlock = 4;
// Rays are cast in tiles of kTile x kTile pixels, the unit the threads take turns on.
constexpr std::int64_t kTile = 32;

struct BlockGrid {
  std::int64_t n[3] = {0, 0, 0};
  std::vector<unsigned char> transparent;  // x fastest; 1 for a transparent block (while building)
  // Per block: 0 when it is not transparent, else the chessboard distance (in blocks, at most
  // 255) to the nearest block that is not, blocks beyond the grid counting as transparent. A
  // block at distance D sits in the middle of a cube of 2 D - 1 blocks a side that are all
  // transparent, which a ray can cross in one jump.
  std::vector<unsigned char> distance;

  BlockGrid(const Brick& b, const Table& table, bool enabled) {
    if (!enabled) return;
    b.voxels.visit([&](auto voxels) { build(b, voxels.data(), table); });
    chessboard_distance();
    std::vector<unsigned char>().swap(transparent);  // only the distances are needed from here
  }

  template <StoredVoxel T>
  void build(const Brick& b, const T* voxels, const Table& table) {
    for (int a = 0; a < 3; ++a) n[a] = (b.owned.hi[a] - b.owned.lo[a] + kBlock - 1) / kBlock;
    transparent.assign(static_cast<std::size_t>(n[0] * n[1] * n[2]), 0);
    const std::int64_t nx = b.dims[0], nxy = b.dims[0] * b.dims[1];
    for (std::int64_t bz = 0; bz < n[2]; ++bz)
      for (std::int64_t by = 0; by < n[1]; ++by)
        for (std::int64_t bx = 0; bx < n[0]; ++bx) {
          // The voxels of the block's cells: [lo + k B, min(lo + (k+1) B, hi)] inclusive.
          std::int64_t v0[3], v1[3];
          const std::int64_t bk[3] = {bx, by, bz};
          for (int a = 0; a < 3; ++a) {
            v0[a] = b.owned.lo[a] + bk[a] * kBlock - b.origin[a];
            v1[a] = std::min(b.owned.lo[a] + (bk[a] + 1) * kBlock, b.owned.hi[a]) - b.origin[a];
          }
          float lo = std::numeric_limits<float>::max(), hi = std::numeric_limits<float>::lowest();
          for (std::int64_t z = v0[2]; z <= v1[2]; ++z)
            for (std::int64_t y = v0[1]; y <= v1[1]; ++y) {
              const T* row = voxels + z * nxy + y * nx;
              for (std::int64_t x = v0[0]; x <= v1[0]; ++x) {
                lo = std::min(lo, static_cast<float>(row[x]));
                hi = std::max(hi, static_cast<float>(row[x]));
              }
            }
          transparent[static_cast<std::size_t>((bz * n[1] + by) * n[0] + bx)] = table.transparent(lo, hi) ? 1 : 0;
        }
  }

  // The distance transform in two raster passes over the 13 neighbours already visited.
  void chessboard_distance() {
    std::vector<int> dist(transparent.size());
    for (std::size_t i = 0; i < dist.size(); ++i) dist[i] = transparent[i] ? 255 : 0;
    const auto at = [&](std::int64_t x, std::int64_t y, std::int64_t z) -> int* {
      if (x < 0 || y < 0 || z < 0 || x >= n[0] || y >= n[1] || z >= n[2]) return nullptr;
      return &dist[static_cast<std::size_t>((z * n[1] + y) * n[0] + x)];
    };
    for (int pass = 0; pass < 2; ++pass) {
      const std::int64_t step = pass == 0 ? 1 : -1;
      for (std::int64_t zi = 0; zi < n[2]; ++zi)
        for (std::int64_t yi = 0; yi < n[1]; ++yi)
          for (std::int64_t xi = 0; xi < n[0]; ++xi) {
            const std::int64_t x = pass == 0 ? xi : n[0] - 1 - xi, y = pass == 0 ? yi : n[1] - 1 - yi,
                               z = pass == 0 ? zi : n[2] - 1 - zi;
            int& here = *at(x, y, z);
            if (here == 0) continue;
            // The neighbours before this block in the pass's raster order.
            for (std::int64_t dz = -1; dz <= 0; ++dz)
              for (std::int64_t dy = -1; dy <= 1; ++dy)
                for (std::int64_t dx = -1; dx <= 1; ++dx) {
                  if (dz == 0 && (dy > 0 || (dy == 0 && dx >= 0))) continue;
                  if (const int* nb = at(x + step * dx, y + step * dy, z + step * dz))
                    here = std::min(here, *nb + 1);
                }
          }
    }
    distance.resize(dist.size());
    for (std::size_t i = 0; i < dist.size(); ++i) distance[i] = static_cast<unsigned char>(std::min(dist[i], 255));
  }
};

// True when the whole box [lo, hi] lies outside (n . v > d) one of the planes `clip` (count of
// them): nothing in it is kept.
inline bool box_clipped_away(const double lo[3], const double hi[3], const double (*clip)[4], int count) {
  for (int p = 0; p < count; ++p) {
    double nearest = 0;  // the smallest n . v over the box's corners
    for (int a = 0; a < 3; ++a) nearest += clip[p][a] * (clip[p][a] > 0 ? lo[a] : hi[a]);
    if (nearest > clip[p][3]) return true;
  }
  return false;
}

// The box [lo, hi] cut down by the clip planes normal to an axis (the faces of a clip box);
// empty (lo > hi on some axis) when nothing is left. The other planes leave it as it is.
inline void clip_box_by_axis_planes(double lo[3], double hi[3], const double (*clip)[4], int count) {
  for (int p = 0; p < count; ++p) {
    int axis = -1, nonzero = 0;
    for (int a = 0; a < 3; ++a)
      if (clip[p][a] != 0) {
        axis = a;
        ++nonzero;
      }
    if (nonzero != 1) continue;
    const double bound = clip[p][3] / clip[p][axis];
    if (clip[p][axis] > 0) hi[axis] = std::min(hi[axis], bound);
    else lo[axis] = std::max(lo[axis], bound);
  }
}

// The occupied hull (the SIMD renderer's first skipping step): the blocks that are not
// transparent, as boxes in voxel coordinates (a run of them along x is one box). A sample
// outside every box lies in a transparent block, so it adds nothing. Per view, each box's
// pixels (the bounding rectangle of its projection) and its range of ray parameters bound, for
// every ray, the samples that can add anything: a ray whose pixel no box covers is skipped
// whole, the others start at the nearest covering box's near side and stop after the farthest
// one's far side, and the block skipper takes over in between. Cells of 2^3 blocks instead
// made the CT head 4-5 % slower (fewer boxes, looser bounds); the boxes' cost is 1-2 % of a
// frame.
//
// Every box is widened by this many voxels each way: far more than the rounding of a sample's
// float position (below 1e-3 voxel), so no sample in a block that is not transparent can fall
// outside its box.
constexpr double kHullMargin = 0.05;

// Blocks x0..x1-1 of the block row (y, z); 16 bytes.
struct HullBox {
  std::int32_t x0, x1, y, z;
};

struct ProjectedBox {
  Rect pixels;           // every pixel whose ray can cross the box
  double t_near, t_far;  // the ray parameters (world units from the ray's origin) it can cross it at
};

// The occupied hull of a brick from its block distances (none when skipping is off).
inline std::vector<HullBox> hull_boxes(const BlockGrid& grid) {
  std::vector<HullBox> boxes;
  if (grid.distance.empty()) return boxes;
  const auto opaque = [&](std::int64_t x, std::int64_t y, std::int64_t z) {
    return grid.distance[static_cast<std::size_t>((z * grid.n[1] + y) * grid.n[0] + x)] == 0;
  };
  for (std::int64_t z = 0; z < grid.n[2]; ++z)
    for (std::int64_t y = 0; y < grid.n[1]; ++y)
      for (std::int64_t x = 0; x < grid.n[0];) {
        if (!opaque(x, y, z)) {
          ++x;
          continue;
        }
        const std::int64_t first = x;
        while (x < grid.n[0] && opaque(x, y, z)) ++x;
        boxes.push_back({static_cast<std::int32_t>(first), static_cast<std::int32_t>(x), static_cast<std::int32_t>(y),
                         static_cast<std::int32_t>(z)});
      }
  return boxes;
}

// The pixels whose rays can cross the box [lo, hi] of voxel coordinates: the bounding rectangle
// of its projected corners, widened by two pixels (pixel x's ray goes through x + 0.5 of the
// projection); the whole image when a corner is not in front of a perspective eye.
inline Rect projected_pixels(const double lo[3], const double hi[3], const Camera& camera, const VolumeFrame& frame) {
  const Rect all{0, 0, camera.width, camera.height};
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  for (int corner = 0; corner < 8; ++corner) {
    Vec3d v;
    for (int a = 0; a < 3; ++a) v[a] = (corner >> a & 1) ? hi[a] : lo[a];
    double px, py;
    if (!camera.project(frame.to_world(v), px, py)) return all;
    x0 = std::min(x0, px);
    y0 = std::min(y0, py);
    x1 = std::max(x1, px);
    y1 = std::max(y1, py);
  }
  const auto clampi = [](double v, std::int64_t size) {
    return static_cast<std::int64_t>(std::clamp(v, 0.0, static_cast<double>(size)));
  };
  return intersect(all, Rect{clampi(std::floor(x0) - 2, camera.width), clampi(std::floor(y0) - 2, camera.height),
                             clampi(std::ceil(x1) + 2, camera.width), clampi(std::ceil(y1) + 2, camera.height)});
}

// The voxel coordinates [lo, hi] of a hull box of the brick owning `owned`: its blocks' cells,
// from lo + first B to lo + end B (or the owned box's end), which hold every sample position the
// block lookup puts in them, widened by the margin.
inline void hull_box_bounds(const HullBox& hull, const Box3& owned, double lo[3], double hi[3]) {
  const std::int64_t first[3] = {hull.x0, hull.y, hull.z}, end[3] = {hull.x1, hull.y + 1, hull.z + 1};
  for (int a = 0; a < 3; ++a) {
    lo[a] = static_cast<double>(owned.lo[a] + first[a] * kBlock) - kHullMargin;
    hi[a] = static_cast<double>(std::min(owned.lo[a] + end[a] * kBlock, owned.hi[a])) + kHullMargin;
  }
}

// Removes from the hull `boxes` of the brick owning `owned` those that one of the clip planes
// `clip` (count of them) cuts away whole: no ray takes a sample in them.
inline void drop_clipped_boxes(std::vector<HullBox>& boxes, const Box3& owned, const double (*clip)[4], int count) {
  if (count == 0) return;
  std::erase_if(boxes, [&](const HullBox& hull) {
    double lo[3], hi[3];
    hull_box_bounds(hull, owned, lo, hi);
    return box_clipped_away(lo, hi, clip, count);
  });
}

// The boxes as `camera` sees them, those that cover a pixel of its image, into `out`.
// Orthographic rays start on the image plane, so a point's ray parameter is its depth along
// the view; perspective rays start at the eye, so it is the point's distance from the eye.
inline void project_hull(const std::vector<HullBox>& boxes, const Box3& owned, const Camera& camera,
                         const VolumeFrame& frame, std::vector<ProjectedBox>& out) {
  out.clear();
  for (const HullBox& hull : boxes) {
    double lo[3], hi[3];
    hull_box_bounds(hull, owned, lo, hi);
    const Rect pixels = projected_pixels(lo, hi, camera, frame);
    if (pixels.empty()) continue;
    double t_near = std::numeric_limits<double>::infinity(), t_far = -t_near;
    double wlo[3] = {t_near, t_near, t_near}, whi[3] = {t_far, t_far, t_far};
    for (int corner = 0; corner < 8; ++corner) {
      Vec3d v;
      for (int a = 0; a < 3; ++a) v[a] = (corner >> a & 1) ? hi[a] : lo[a];
      const Vec3d w = frame.to_world(v), rel = w - camera.position;
      const double t = camera.perspective ? std::sqrt(dot(rel, rel)) : dot(rel, camera.forward);
      t_near = std::min(t_near, t);
      t_far = std::max(t_far, t);
      for (int a = 0; a < 3; ++a) {
        wlo[a] = std::min(wlo[a], w[a]);
        whi[a] = std::max(whi[a], w[a]);
      }
    }
    if (camera.perspective) {
      // The nearest point of the box to the eye need not be a corner.
      double gap = 0;
      for (int a = 0; a < 3; ++a) {
        const double e = camera.position[a], d = e < wlo[a] ? wlo[a] - e : (e > whi[a] ? e - whi[a] : 0.0);
        gap += d * d;
      }
      t_near = std::sqrt(gap);
    }
    out.push_back({pixels, t_near, t_far});
  }
}

// The hull's bounds for the rays of `tile`: near[i] and far[i] for pixel i of the tile (row by
// row, tile.width() a row); near > far for a ray that no box covers.
inline void tile_hull(const std::vector<ProjectedBox>& boxes, const Rect& tile, double* near, double* far) {
  const std::int64_t w = tile.width(), count = tile.area();
  std::fill(near, near + count, std::numeric_limits<double>::infinity());
  std::fill(far, far + count, -std::numeric_limits<double>::infinity());
  for (const ProjectedBox& box : boxes) {
    const Rect r = intersect(box.pixels, tile);
    if (r.empty()) continue;
    for (std::int64_t y = r.y0; y < r.y1; ++y) {
      double* n = near + (y - tile.y0) * w - tile.x0;
      double* f = far + (y - tile.y0) * w - tile.x0;
      for (std::int64_t x = r.x0; x < r.x1; ++x) {
        n[x] = std::min(n[x], box.t_near);
        f[x] = std::max(f[x], box.t_far);
      }
    }
  }
}

// The parameter interval [t_in, t_out] where the line o + t d is inside [lo, hi] on every
// axis; empty (t_in > t_out) when it misses.
inline void slab(const double o[3], const double d[3], const double lo[3], const double hi[3], double& t_in,
          double& t_out) {
  t_in = -std::numeric_limits<double>::infinity();
  t_out = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a) {
    if (d[a] == 0.0) {
      if (o[a] < lo[a] || o[a] > hi[a]) {
        t_in = 1;
        t_out = 0;
        return;
      }
      continue;
    }
    double t1 = (lo[a] - o[a]) / d[a], t2 = (hi[a] - o[a]) / d[a];
    if (t1 > t2) std::swap(t1, t2);
    t_in = std::max(t_in, t1);
    t_out = std::min(t_out, t2);
  }
}

// Where the line o + t d, inside the box [lo, hi], leaves it: the nearest far face, with
// `inv_d` the reciprocals of d (infinite for a zero component, whose faces are never reached).
inline double box_exit(const double o[3], const double inv_d[3], const double lo[3], const double hi[3]) {
  double t_out = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a) {
    if (std::isinf(inv_d[a])) continue;
    t_out = std::min(t_out, ((inv_d[a] > 0 ? hi[a] : lo[a]) - o[a]) * inv_d[a]);
  }
  return t_out;
}

// Headlight shading terms; the specular power comes from a table over n.l in [0, 1].
struct Lighting {
  float ambient = 0, diffuse = 0;
  static constexpr int kSpecularEntries = 1024;
  std::vector<float> specular;  // specular * x^shininess at x = i / (entries - 1)

  explicit Lighting(const Shading& s)
      : ambient(static_cast<float>(s.ambient)), diffuse(static_cast<float>(s.diffuse)) {
    specular.resize(kSpecularEntries);
    for (int i = 0; i < kSpecularEntries; ++i)
      specular[static_cast<std::size_t>(i)] =
          static_cast<float>(s.specular * std::pow(i / double(kSpecularEntries - 1), s.shininess));
  }
};

// Gradient opacity (RenderOptions::gradient_opacity): the factor f(m) of a gradient magnitude
// m, piecewise linear as a sum of clamped ramps, first + sum_i min(max(m - start_i, 0), width_i)
// * slope_i (the same float arithmetic in both renderers; a magnitude that is not a number, from
// a NaN voxel nearby, counts as 0), and the step correction: a step of length s through a sample of opacity a per unit
// has opacity 1 - (1 - f a)^(s / unit).
struct GradientOpacity {
  struct Ramp {
    float start, width, slope;
  };
  std::vector<Ramp> ramps;
  float first = 1;     // f below the first point
  float exponent = 1;  // dt / unit: a full step's exponent
  double unit = 1;     // the opacity unit, world length

  // From the points (g, f) (checked by the caller: g increasing, f in [0, 1]), the step `dt`
  // and the opacity unit.
  GradientOpacity(const std::vector<std::array<double, 2>>& points, double dt, double opacity_unit)
      : first(static_cast<float>(points.at(0)[1])),
        exponent(static_cast<float>(dt / opacity_unit)),
        unit(opacity_unit) {
    for (std::size_t i = 1; i < points.size(); ++i) {
      const double width = points[i][0] - points[i - 1][0];
      ramps.push_back({static_cast<float>(points[i - 1][0]), static_cast<float>(width),
                       static_cast<float>((points[i][1] - points[i - 1][1]) / width)});
    }
  }

  float factor(float magnitude) const {
    const float m = magnitude == magnitude ? magnitude : 0.0f;
    float f = first;
    for (const Ramp& r : ramps) f = f + std::min(std::max(m - r.start, 0.0f), r.width) * r.slope;
    return std::clamp(f, 0.0f, 1.0f);
  }

  // The extinction per world unit of a sample of opacity `unit_alpha` per unit, scaled by
  // `factor`.
  double kappa(float unit_alpha, float factor) const {
    const double fa = static_cast<double>(factor) * static_cast<double>(unit_alpha);
    return fa >= 1.0 ? 1e30 : std::min(-std::log1p(-fa) / unit, 1e30);
  }
};

// What every ray of one view of one brick shares.
struct View {
  const Brick* brick = nullptr;
  const Table* table = nullptr;
  const BlockGrid* blocks = nullptr;
  const Lighting* light = nullptr;
  const VoxelRecords* records = nullptr;  // may be empty (then gradients are computed per sample)
  // The occupied hull as this view sees it (the SIMD renderer's), or null: no hull skipping.
  const std::vector<ProjectedBox>* hull = nullptr;
  const Camera* camera = nullptr;
  VolumeFrame frame;
  Dims3 volume_dims{0, 0, 0};
  double dt = 0, inv_dt = 0;
  float termination = 1;
  float inv_spacing[3] = {1, 1, 1};
  // In voxel coordinates: the whole domain, the owned box and the stored voxel (0, 0, 0).
  double dom_lo[3] = {0, 0, 0}, dom_hi[3] = {0, 0, 0}, own_lo[3] = {0, 0, 0}, own_hi[3] = {0, 0, 0};
  double org[3] = {0, 0, 0};
  const GradientOpacity* gradient_opacity = nullptr;  // null: off
  int clip_count = 0;                  // clip planes (n, d) in voxel coordinates: keep n . v <= d
  double clip[kMaxClipPlanes][4] = {};
  bool simd_fault = false;  // test hook: the SIMD renderer drops the last lane of every packet

  // Fills the boxes, the origin and inv_dt from `brick`, `volume_dims` and `dt`.
  void set_boxes() {
    inv_dt = 1.0 / dt;
    for (int a = 0; a < 3; ++a) {
      dom_lo[a] = 0;
      dom_hi[a] = static_cast<double>(volume_dims[a] - 1);
      own_lo[a] = static_cast<double>(brick->owned.lo[a]);
      own_hi[a] = static_cast<double>(brick->owned.hi[a]);
      org[a] = static_cast<double>(brick->origin[a]);
    }
  }
};

// One pixel's ray in voxel coordinates, o + t d, and the lattice samples t_k = t0 + k dt of it
// that the brick owns: k_begin..k_end; k_last is the ray's last sample in the whole domain,
// whose step is cut short at t_exit. `light` points back to the eye (the headlight).
struct Ray {
  double o[3] = {0, 0, 0}, d[3] = {0, 0, 0}, inv_d[3] = {0, 0, 0};
  double t0 = 0, t_exit = 0;
  std::int64_t k_begin = 0, k_end = -1, k_last = -1;
  float light[3] = {0, 0, 0};
};

// The clip step of the ray interval: of the lattice samples k_begin..k_end of the ray o + t d
// from t0, the run whose positions keep n . v <= d on every clip plane (the region is convex,
// so they are one run: found from each plane's crossing, a sample wider each way, then
// shrunk by testing its two ends). The samples keep their lattice positions.
inline void clip_samples(const View& view, const double o[3], const double d[3], double t0, std::int64_t& k_begin,
                         std::int64_t& k_end) {
  double t_lo = -std::numeric_limits<double>::infinity(), t_hi = std::numeric_limits<double>::infinity();
  bool outside = false;  // parallel to a plane, on its far side
  for (int p = 0; p < view.clip_count; ++p) {
    const double* plane = view.clip[p];
    const double along = plane[0] * d[0] + plane[1] * d[1] + plane[2] * d[2];
    const double room = plane[3] - (plane[0] * o[0] + plane[1] * o[1] + plane[2] * o[2]);
    if (along > 0) t_hi = std::min(t_hi, room / along);
    else if (along < 0) t_lo = std::max(t_lo, room / along);
    else outside = outside || room < 0;
  }
  const double first = static_cast<double>(k_begin), last = static_cast<double>(k_end);
  if (outside || !(t_lo <= t_hi)) {
    k_begin = k_end + 1;
    return;
  }
  k_begin = static_cast<std::int64_t>(std::clamp(std::floor((t_lo - t0) * view.inv_dt) - 1.0, first, last + 1.0));
  k_end = static_cast<std::int64_t>(std::clamp(std::ceil((t_hi - t0) * view.inv_dt) + 1.0, first - 1.0, last));
  const auto kept = [&](std::int64_t k) {
    const double t = t0 + static_cast<double>(k) * view.dt;
    const double v[3] = {o[0] + t * d[0], o[1] + t * d[1], o[2] + t * d[2]};
    for (int p = 0; p < view.clip_count; ++p) {
      const double* plane = view.clip[p];
      if (plane[0] * v[0] + plane[1] * v[1] + plane[2] * v[2] > plane[3]) return false;
    }
    return true;
  };
  while (k_begin <= k_end && !kept(k_begin)) ++k_begin;
  while (k_end >= k_begin && !kept(k_end)) --k_end;
}

// The ray interval step: the ray through pixel (px, py), clipped once to the run of lattice
// samples whose positions lie in the brick's half-open owned box and inside the clip planes.
// False when the brick owns none of them. Every brick finds the same lattice, which is what
// makes P = 1 equal P = N.
inline bool ray_interval(const View& view, std::int64_t px, std::int64_t py, Ray& ray) {
  Vec3d wo, wd;
  view.camera->ray(px, py, wo, wd);
  const Vec3d vo = view.frame.to_voxel(wo), vd = view.frame.direction_to_voxel(wd);
  double* o = ray.o;
  double* d = ray.d;
  for (int a = 0; a < 3; ++a) {
    o[a] = vo[a];
    d[a] = vd[a];
    ray.light[a] = static_cast<float>(-wd[a]);
  }
  const double dt = view.dt;
  // The global lattice: from where the ray enters the whole domain.
  double t_enter, t_exit;
  slab(o, d, view.dom_lo, view.dom_hi, t_enter, t_exit);
  if (view.camera->perspective) t_enter = std::max(t_enter, 0.0);
  if (!(t_enter < t_exit)) return false;
  const double t0 = t_enter;
  // The last lattice index before the exit, found the same way by every brick.
  const double span = (t_exit - t0) / dt;
  std::int64_t k_last = static_cast<std::int64_t>(std::min(std::ceil(span), 4.0e15)) - 1;
  while (k_last >= 0 && t0 + static_cast<double>(k_last) * dt >= t_exit) --k_last;
  while (t0 + static_cast<double>(k_last + 1) * dt < t_exit) ++k_last;
  if (k_last < 0) return false;
  // This brick's part of the ray, widened by a sample each way, then clipped to the run of
  // samples whose positions the brick owns. Every coordinate of o + t_k d is monotonic in k,
  // so the owned samples are one run, found by testing its two ends only.
  double t_in, t_out;
  slab(o, d, view.own_lo, view.own_hi, t_in, t_out);
  if (!(t_in <= t_out)) return false;
  const double kb = std::clamp(std::floor((t_in - t0) / dt) - 1.0, 0.0, static_cast<double>(k_last));
  const double ke = std::clamp(std::ceil((t_out - t0) / dt) + 1.0, 0.0, static_cast<double>(k_last));
  auto k_begin = static_cast<std::int64_t>(kb), k_end = static_cast<std::int64_t>(ke);
  const auto owns = [&](std::int64_t k) {
    const double t = t0 + static_cast<double>(k) * dt;
    const double p0 = o[0] + t * d[0], p1 = o[1] + t * d[1], p2 = o[2] + t * d[2];
    return p0 >= view.own_lo[0] && p0 < view.own_hi[0] && p1 >= view.own_lo[1] && p1 < view.own_hi[1] &&
           p2 >= view.own_lo[2] && p2 < view.own_hi[2];
  };
  while (k_begin <= k_end && !owns(k_begin)) ++k_begin;
  while (k_end >= k_begin && !owns(k_end)) --k_end;
  if (view.clip_count > 0) clip_samples(view, o, d, t0, k_begin, k_end);
  ray.t0 = t0;
  ray.t_exit = t_exit;
  ray.k_begin = k_begin;
  ray.k_end = k_end;
  ray.k_last = k_last;
  for (int a = 0; a < 3; ++a) ray.inv_d[a] = d[a] != 0 ? 1.0 / d[a] : std::numeric_limits<double>::infinity();
  return k_begin <= k_end;
}

// A run of lattice samples first..last (empty when first > last).
struct Run {
  std::int64_t first = 0, last = -1;
};

// The block of sample k, and of the cube of transparent blocks around it (its chessboard
// distance `reach`, 0 for a block that is not transparent) the last lattice sample before the
// ray leaves it, with a margin for the rounding of the reciprocals, so that no sample past the
// exit is ever skipped.
inline double block_exit(const View& view, const Ray& ray, std::int64_t k, double& reach) {
  const BlockGrid& blocks = *view.blocks;
  const double inv_block = 1.0 / static_cast<double>(kBlock);
  const double* o = ray.o;
  const double* d = ray.d;
  const double* own_lo = view.own_lo;
  const double t = ray.t0 + static_cast<double>(k) * view.dt;
  const double p0 = o[0] + t * d[0], p1 = o[1] + t * d[1], p2 = o[2] + t * d[2];
  const auto bx = static_cast<std::int64_t>((p0 - own_lo[0]) * inv_block);
  const auto by = static_cast<std::int64_t>((p1 - own_lo[1]) * inv_block);
  const auto bz = static_cast<std::int64_t>((p2 - own_lo[2]) * inv_block);
  reach = static_cast<double>(blocks.distance[static_cast<std::size_t>((bz * blocks.n[1] + by) * blocks.n[0] + bx)]);
  const double around = reach > 0 ? reach - 1 : 0;
  const double blo[3] = {own_lo[0] + (static_cast<double>(bx) - around) * kBlock,
                         own_lo[1] + (static_cast<double>(by) - around) * kBlock,
                         own_lo[2] + (static_cast<double>(bz) - around) * kBlock};
  const double bhi[3] = {blo[0] + (2 * around + 1) * kBlock, blo[1] + (2 * around + 1) * kBlock,
                         blo[2] + (2 * around + 1) * kBlock};
  return std::floor((box_exit(o, ray.inv_d, blo, bhi) - ray.t0) * view.inv_dt - 1e-6);
}

// The block skipper: from sample k on, jumps over the samples of transparent blocks (adding
// them to `skipped`), up to the last lattice sample before each one's exit, and returns the
// samples of the next other block up to its exit, to be taken without looking at the blocks
// again. Its first is past ray.k_end when no sample is left. A sample taken in a transparent
// block by the rounding of an exit adds nothing, so the image is that of a test per sample.
inline Run next_run(const View& view, const Ray& ray, std::int64_t k, std::int64_t& skipped) {
  if (view.blocks->distance.empty()) return {k, ray.k_end};
  while (k <= ray.k_end) {
    double reach = 0;
    const double next = block_exit(view, ray, k, reach);
    if (reach == 0)
      return {k, static_cast<std::int64_t>(std::clamp(next, static_cast<double>(k), static_cast<double>(ray.k_end)))};
    const std::int64_t resume = next > static_cast<double>(k + 1)
                                    ? static_cast<std::int64_t>(std::min(next, static_cast<double>(ray.k_end + 1)))
                                    : k + 1;
    skipped += resume - k;
    k = resume;
  }
  return {k, k - 1};
}

// The final step of a ray ends at the domain's face: the opacity of the part `s` of a step
// through a sample of extinction `kappa`.
inline float partial_step_alpha(float kappa, double s) {
  return static_cast<float>(-std::expm1(-static_cast<double>(kappa) * s));
}

// The opacity of the ray's last sample in the whole domain (ray.k_last), of extinction
// `kappa`: only the part of its step before the ray leaves the domain counts.
inline float last_step_alpha(const View& view, const Ray& ray, float kappa) {
  return partial_step_alpha(kappa, ray.t_exit - (ray.t0 + static_cast<double>(ray.k_last) * view.dt));
}

// RayCounts `count` samples as skipped outside the occupied hull (and so as skipped empty).
inline void count_outside_hull(RayCounts& n, std::int64_t count) {
  n.skipped_empty += count;
  n.skipped_hull += count;
}

// The hull clip step: of the samples of `ray`, those that the occupied hull leaves, from its
// bounds `near`..`far` for this ray (near > far when no box covers it), a sample more each way
// for the rounding of the parameters. RayCounts the samples before them (all of them when the run
// is empty) as outside the hull; those after it are the caller's to count.
inline Run hull_run(const View& view, const Ray& ray, double near, double far, RayCounts& n) {
  if (!(near <= far)) {
    count_outside_hull(n, ray.k_end - ray.k_begin + 1);
    return {ray.k_end + 1, ray.k_end};
  }
  const double lo = static_cast<double>(ray.k_begin), hi = static_cast<double>(ray.k_end);
  const Run run{static_cast<std::int64_t>(std::clamp(std::floor((near - ray.t0) * view.inv_dt) - 1.0, lo, hi + 1.0)),
                static_cast<std::int64_t>(std::clamp(std::ceil((far - ray.t0) * view.inv_dt) + 1.0, lo - 1.0, hi))};
  if (run.first > run.last) count_outside_hull(n, ray.k_end - ray.k_begin + 1);
  else count_outside_hull(n, run.first - ray.k_begin);
  return run;
}

// The eight corner gradients of one cell (corner c at offset (c & 1, c >> 1 & 1, c >> 2 & 1)),
// computed from the voxels and ghost layers around it.
template <StoredVoxel T>
inline void cell_gradients(const Brick& brick, const T* vox, const Dims3& volume_dims, const std::int64_t cell[3],
                           float g[8][3]) {
  const std::int64_t nx = brick.dims[0], nxy = brick.dims[0] * brick.dims[1];
  const std::int64_t stride[3] = {1, nx, nxy};
  const std::int64_t base = cell[0] + nx * cell[1] + nxy * cell[2];
  bool interior = true;
  for (int a = 0; a < 3; ++a) {
    const std::int64_t global = brick.origin[a] + cell[a];
    interior = interior && cell[a] >= 1 && cell[a] + 2 < brick.dims[a] && global >= 1 && global + 2 < volume_dims[a];
  }
#pragma GCC unroll 8
  for (int c = 0; c < 8; ++c) {
    const std::int64_t off[3] = {c & 1, c >> 1 & 1, c >> 2 & 1};
    const std::int64_t i = base + off[0] + nx * off[1] + nxy * off[2];
    if (interior) {
      g[c][0] = 0.5f * difference(vox, i + 1, i - 1);
      g[c][1] = 0.5f * difference(vox, i + nx, i - nx);
      g[c][2] = 0.5f * difference(vox, i + nxy, i - nxy);
    } else {
      for (int a = 0; a < 3; ++a) {
        const std::int64_t local = cell[a] + off[a];
        g[c][a] = axis_gradient(vox, i, stride[a], local, brick.origin[a] + local, brick.dims[a], volume_dims[a]);
      }
    }
  }
}

}  // namespace sortlast::raycast
