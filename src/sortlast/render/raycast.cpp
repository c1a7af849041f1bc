#include "sortlast/render/raycast.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <limits>
#include <string>
#include <stdexcept>
#include <type_traits>

namespace sortlast {

namespace {

// One entry of the transfer table: everything a sample looks up, in one 16-byte load.
struct TableEntry {
  float alpha = 0;    // opacity of one full step
  float kappa = 0;    // extinction per world unit (for a shorter final step)
  float r = 0, g = 0, b = 0;  // unpremultiplied colour
};

// The transfer function sampled over the volume's value range [lo, hi], opacities corrected for
// the step `dt`, and looked up by stored voxel values: index() maps a stored value v to the entry
// of the value v * slope + intercept.
struct Table {
  float vmin = 0, scale = 0;
  int last = 0;
  std::vector<float> alpha;     // opacity of one full step
  std::vector<float> kappa;     // extinction per world unit (for a shorter final step)
  std::vector<float> rgb;       // unpremultiplied colour, 3 per entry

  Table(const TransferFunction& tf, const VolumeInfo& info, double dt, double unit, int entries,
        const VoxelScaling& scaling) {
    const double lo = info.min_value, hi = info.max_value;
    const int n = hi > lo ? entries : 1;
    last = n - 1;
    // In stored units: (v - vmin) * scale is (v * slope + intercept - lo) * (n - 1) / (hi - lo).
    vmin = scaling.identity() ? info.min_value : static_cast<float>((lo - scaling.intercept) / scaling.slope);
    scale = hi > lo ? static_cast<float>((n - 1) / (hi - lo) * scaling.slope) : 0.0f;
    alpha.resize(static_cast<std::size_t>(n));
    kappa.resize(static_cast<std::size_t>(n));
    rgb.resize(3 * static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) {
      const double v = n > 1 ? lo + (hi - lo) * i / (n - 1) : lo;
      const auto c = tf.evaluate(v, lo, hi);
      const double a = std::clamp(c[3], 0.0, 1.0);
      const double k = a >= 1.0 ? 1e30 : -std::log1p(-a) / unit;
      const auto s = static_cast<std::size_t>(i);
      kappa[s] = static_cast<float>(std::min(k, 1e30));
      alpha[s] = static_cast<float>(-std::expm1(-k * dt));
      for (int ch = 0; ch < 3; ++ch) rgb[3 * s + static_cast<std::size_t>(ch)] = static_cast<float>(c[static_cast<std::size_t>(ch)]);
    }
    index_opacity();
    lookup.resize(static_cast<std::size_t>(n));
    for (std::size_t i = 0; i < lookup.size(); ++i)
      lookup[i] = TableEntry{alpha[i], kappa[i], rgb[3 * i], rgb[3 * i + 1], rgb[3 * i + 2]};
  }
  std::vector<TableEntry> lookup;  // the entries packed for the ray loop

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

// The parameter interval [t_in, t_out] where the line o + t d is inside [lo, hi] on every
// axis; empty (t_in > t_out) when it misses.
void slab(const double o[3], const double d[3], const double lo[3], const double hi[3], double& t_in,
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

// What every ray of one view of one brick shares.
struct View {
  const Brick* brick = nullptr;
  const Table* table = nullptr;
  const BlockGrid* blocks = nullptr;
  const Lighting* light = nullptr;
  const Camera* camera = nullptr;
  VolumeFrame frame;
  Dims3 volume_dims{0, 0, 0};
  double dt = 0;
  float termination = 1;
  float inv_spacing[3] = {1, 1, 1};
};

// What a set of rays counted.
struct Counts {
  std::int64_t rays = 0, samples = 0, shaded = 0, skipped_empty = 0, skipped_terminated = 0;
};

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

// Casts the rays of the pixels of `tile` into `image`, adding what it did to `counts`; `vox` is
// the brick's stored voxels.
template <bool Shade, StoredVoxel T>
void cast_tile(const View& view, const T* vox, const Rect& tile, Image<RGBA32>& image, Counts& counts) {
  const Brick& brick = *view.brick;
  const Table& table = *view.table;
  const BlockGrid& blocks = *view.blocks;
  const Camera& camera = *view.camera;
  const double dt = view.dt;
  double dom_lo[3], dom_hi[3], own_lo[3], own_hi[3];
  for (int a = 0; a < 3; ++a) {
    dom_lo[a] = 0;
    dom_hi[a] = static_cast<double>(view.volume_dims[a] - 1);
    own_lo[a] = static_cast<double>(brick.owned.lo[a]);
    own_hi[a] = static_cast<double>(brick.owned.hi[a]);
  }
  const std::int64_t nx = brick.dims[0], nxy = brick.dims[0] * brick.dims[1];
  const double org[3] = {static_cast<double>(brick.origin[0]), static_cast<double>(brick.origin[1]),
                         static_cast<double>(brick.origin[2])};
  const TableEntry* entries = table.lookup.data();
  const unsigned char* distance = blocks.distance.data();
  const bool skipping = !blocks.distance.empty();
  const double inv_dt = 1.0 / dt;
  const double inv_block = 1.0 / static_cast<double>(kBlock);
  Counts n;

  for (std::int64_t py = tile.y0; py < tile.y1; ++py) {
    RGBA32* row = image.data() + py * image.width();
    for (std::int64_t px = tile.x0; px < tile.x1; ++px) {
      Vec3d wo, wd;
      camera.ray(px, py, wo, wd);
      const Vec3d vo = view.frame.to_voxel(wo), vd = view.frame.direction_to_voxel(wd);
      const double o[3] = {vo[0], vo[1], vo[2]}, d[3] = {vd[0], vd[1], vd[2]};
      // The global lattice: from where the ray enters the whole domain.
      double t_enter, t_exit;
      slab(o, d, dom_lo, dom_hi, t_enter, t_exit);
      if (camera.perspective) t_enter = std::max(t_enter, 0.0);
      if (!(t_enter < t_exit)) continue;
      const double t0 = t_enter;
      // The last lattice index before the exit, found the same way by every brick.
      const double span = (t_exit - t0) / dt;
      std::int64_t k_last = static_cast<std::int64_t>(std::min(std::ceil(span), 4.0e15)) - 1;
      while (k_last >= 0 && t0 + static_cast<double>(k_last) * dt >= t_exit) --k_last;
      while (t0 + static_cast<double>(k_last + 1) * dt < t_exit) ++k_last;
      if (k_last < 0) continue;
      // This brick's part of the ray, widened by a sample each way, then clipped to the run of
      // samples whose positions the brick owns. Every coordinate of o + t_k d is monotonic in k,
      // so the owned samples are one run, found by testing its two ends only.
      double t_in, t_out;
      slab(o, d, own_lo, own_hi, t_in, t_out);
      if (!(t_in <= t_out)) continue;
      const double kb = std::clamp(std::floor((t_in - t0) / dt) - 1.0, 0.0, static_cast<double>(k_last));
      const double ke = std::clamp(std::ceil((t_out - t0) / dt) + 1.0, 0.0, static_cast<double>(k_last));
      auto k_begin = static_cast<std::int64_t>(kb), k_end = static_cast<std::int64_t>(ke);
      ++n.rays;
      const auto owns = [&](std::int64_t k) {
        const double t = t0 + static_cast<double>(k) * dt;
        const double p0 = o[0] + t * d[0], p1 = o[1] + t * d[1], p2 = o[2] + t * d[2];
        return p0 >= own_lo[0] && p0 < own_hi[0] && p1 >= own_lo[1] && p1 < own_hi[1] && p2 >= own_lo[2] &&
               p2 < own_hi[2];
      };
      while (k_begin <= k_end && !owns(k_begin)) ++k_begin;
      while (k_end >= k_begin && !owns(k_end)) --k_end;
      if (k_begin > k_end) continue;
      const double inv_d[3] = {d[0] != 0 ? 1.0 / d[0] : std::numeric_limits<double>::infinity(),
                               d[1] != 0 ? 1.0 / d[1] : std::numeric_limits<double>::infinity(),
                               d[2] != 0 ? 1.0 / d[2] : std::numeric_limits<double>::infinity()};

      float lx = 0, ly = 0, lz = 0;
      if constexpr (Shade) {
        lx = static_cast<float>(-wd[0]);
        ly = static_cast<float>(-wd[1]);
        lz = static_cast<float>(-wd[2]);
      }
      std::int64_t corner_cell = -1;  // the cell whose corner values `corner` holds
      float corner[8] = {};
      std::int64_t cached_cell = -1;  // the cell whose corner gradients `grad` holds
      float grad[8][3] = {};
      float cr = 0, cg = 0, cb = 0, ca = 0;
      // The samples go block by block: a transparent block's samples are skipped, up to the
      // last lattice sample before its exit (so none outside it is skipped); the samples of any
      // other block up to its exit are taken without looking at the blocks again. A sample taken
      // in a transparent block by the rounding of an exit adds nothing, so the image is the
      // same as with a test at every sample.
      std::int64_t run_end = -1;  // the last sample of the current opaque block's run
      for (std::int64_t k = k_begin; k <= k_end; ++k) {
        const double t = t0 + static_cast<double>(k) * dt;
        const double p0 = o[0] + t * d[0], p1 = o[1] + t * d[1], p2 = o[2] + t * d[2];
        if (skipping && k > run_end) {
          const auto bx = static_cast<std::int64_t>((p0 - own_lo[0]) * inv_block);
          const auto by = static_cast<std::int64_t>((p1 - own_lo[1]) * inv_block);
          const auto bz = static_cast<std::int64_t>((p2 - own_lo[2]) * inv_block);
          // The block, or the cube of transparent blocks around it, and where the ray leaves it.
          const auto reach = static_cast<double>(distance[static_cast<std::size_t>((bz * blocks.n[1] + by) * blocks.n[0] + bx)]);
          const double around = reach > 0 ? reach - 1 : 0;
          const double blo[3] = {own_lo[0] + (static_cast<double>(bx) - around) * kBlock,
                                 own_lo[1] + (static_cast<double>(by) - around) * kBlock,
                                 own_lo[2] + (static_cast<double>(bz) - around) * kBlock};
          const double bhi[3] = {blo[0] + (2 * around + 1) * kBlock, blo[1] + (2 * around + 1) * kBlock,
                                 blo[2] + (2 * around + 1) * kBlock};
          // The last lattice sample before the exit, with a margin for the rounding of the
          // reciprocals, so that no sample past the exit is skipped.
          const double next = std::floor((box_exit(o, inv_d, blo, bhi) - t0) * inv_dt - 1e-6);
          if (reach > 0) {
            const std::int64_t resume =
                next > static_cast<double>(k + 1) ? static_cast<std::int64_t>(std::min(next, static_cast<double>(k_end + 1))) : k + 1;
            n.skipped_empty += resume - k;
            k = resume - 1;
            continue;
          }
          run_end = static_cast<std::int64_t>(std::clamp(next, static_cast<double>(k), static_cast<double>(k_end)));
        }
        ++n.samples;
        const double q0 = p0 - org[0], q1 = p1 - org[1], q2 = p2 - org[2];
        const auto ix = static_cast<std::int64_t>(q0), iy = static_cast<std::int64_t>(q1),
                   iz = static_cast<std::int64_t>(q2);
        const auto fx = static_cast<float>(q0 - static_cast<double>(ix)),
                   fy = static_cast<float>(q1 - static_cast<double>(iy)),
                   fz = static_cast<float>(q2 - static_cast<double>(iz));
        const std::int64_t base = ix + nx * iy + nxy * iz;
        if (base != corner_cell) {  // a new cell: its corners as floats, for all its samples
          const T* c = vox + base;
          const std::int64_t at[8] = {0, 1, nx, nx + 1, nxy, nxy + 1, nxy + nx, nxy + nx + 1};
          for (int j = 0; j < 8; ++j) corner[j] = static_cast<float>(c[at[j]]);
          corner_cell = base;
        }
        const float c00 = corner[0] + fx * (corner[1] - corner[0]);
        const float c10 = corner[2] + fx * (corner[3] - corner[2]);
        const float c01 = corner[4] + fx * (corner[5] - corner[4]);
        const float c11 = corner[6] + fx * (corner[7] - corner[6]);
        const float c0 = c00 + fy * (c10 - c00), c1 = c01 + fy * (c11 - c01);
        const float value = c0 + fz * (c1 - c0);
        if constexpr (std::is_floating_point_v<T>)
          if (std::isnan(value)) continue;  // a non-finite voxel among the corners: transparent
        const TableEntry& e = entries[table.index(value)];
        float a = e.alpha;
        if (a <= 0.0f) continue;
        ++n.shaded;
        if (k == k_last) {  // the final step ends at the domain's face
          const double s = t_exit - t;
          a = static_cast<float>(-std::expm1(-static_cast<double>(e.kappa) * s));
        }
        float r = e.r, g = e.g, b = e.b;
        if constexpr (Shade) {
          if (base != cached_cell) {
            const std::int64_t cell[3] = {ix, iy, iz};
            cell_gradients(brick, vox, view.volume_dims, cell, grad);
            cached_cell = base;
          }
          float gv[3];
          for (int ch = 0; ch < 3; ++ch) {
            const float g00 = grad[0][ch] + fx * (grad[1][ch] - grad[0][ch]);
            const float g10 = grad[2][ch] + fx * (grad[3][ch] - grad[2][ch]);
            const float g01 = grad[4][ch] + fx * (grad[5][ch] - grad[4][ch]);
            const float g11 = grad[6][ch] + fx * (grad[7][ch] - grad[6][ch]);
            const float h0 = g00 + fy * (g10 - g00), h1 = g01 + fy * (g11 - g01);
            gv[ch] = (h0 + fz * (h1 - h0)) * view.inv_spacing[ch];
          }
          const Lighting& light = *view.light;
          const float len2 = gv[0] * gv[0] + gv[1] * gv[1] + gv[2] * gv[2];
          float factor = light.ambient + light.diffuse, spec = 0;
          if (len2 > 1e-12f) {
            const float ndotl = std::fabs(gv[0] * lx + gv[1] * ly + gv[2] * lz) / std::sqrt(len2);
            factor = light.ambient + light.diffuse * ndotl;
            const auto si = static_cast<std::size_t>(std::min(ndotl, 1.0f) * (Lighting::kSpecularEntries - 1) + 0.5f);
            spec = light.specular[si];
          }
          r = std::min(1.0f, r * factor + spec);
          g = std::min(1.0f, g * factor + spec);
          b = std::min(1.0f, b * factor + spec);
        }
        const float w = (1.0f - ca) * a;
        cr += w * r;
        cg += w * g;
        cb += w * b;
        ca += w;
        if (ca >= view.termination) {
          n.skipped_terminated += k_end - k;
          break;
        }
      }
      if (ca > 0.0f) row[px] = RGBA32{{cr, cg, cb, ca}};
    }
  }
  counts.rays += n.rays;
  counts.samples += n.samples;
  counts.shaded += n.shaded;
  counts.skipped_empty += n.skipped_empty;
  counts.skipped_terminated += n.skipped_terminated;
}

// The pixels the brick's owned box can cover: the bounding box of its projected corners,
// widened by two pixels; the whole image when a corner is behind a perspective eye.
Rect projected_rect(const Box3& owned, const Camera& camera, const VolumeFrame& frame) {
  const Rect all{0, 0, camera.width, camera.height};
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  for (int corner = 0; corner < 8; ++corner) {
    Vec3d v;
    for (int a = 0; a < 3; ++a)
      v[a] = static_cast<double>((corner >> a & 1) ? owned.hi[a] : owned.lo[a]);
    double px, py;
    if (!camera.project(frame.to_world(v), px, py)) return all;
    x0 = std::min(x0, px);
    y0 = std::min(y0, py);
    x1 = std::max(x1, px);
    y1 = std::max(y1, py);
  }
  const auto clampi = [](double v, std::int64_t hi) {
    return static_cast<std::int64_t>(std::clamp(v, 0.0, static_cast<double>(hi)));
  };
  return intersect(all, Rect{clampi(std::floor(x0) - 2, camera.width), clampi(std::floor(y0) - 2, camera.height),
                             clampi(std::ceil(x1) + 2, camera.width), clampi(std::ceil(y1) + 2, camera.height)});
}

double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

double cpu_now() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

}  // namespace

struct BrickRenderer::State {
  const Brick* brick;
  VolumeInfo info;
  RenderOptions options;
  bool active;  // the brick owns samples
  double dt;
  bool shade;
  Table table;
  BlockGrid blocks;
  Lighting light;
  double prepare_seconds = 0, prepare_cpu_seconds = 0;

  State(const Brick& b, const VolumeInfo& i, const TransferFunction& tf, const RenderOptions& o, double d,
        double unit)
      : brick(&b),
        info(i),
        options(o),
        active(!b.owned.empty() && b.voxel_count() > 0),
        dt(d),
        shade(tf.shading.enabled),
        table(tf, i, d, unit, o.table_entries, b.voxels.scaling()),
        blocks(b, table, o.skip_empty_space && active),
        light(tf.shading) {}
};

namespace {

double checked_step(const RenderOptions& options, const VolumeInfo& info) {
  if (!(options.step > 0) || !std::isfinite(options.step))
    throw std::invalid_argument("the sample step must be a positive number");
  if (options.table_entries < 2) throw std::invalid_argument("the transfer table needs 2 entries or more");
  if (options.threads < 1 || options.threads > kMaxRenderThreads)
    throw std::invalid_argument("render threads must be in 1.." + std::to_string(kMaxRenderThreads) + ", not " +
                                std::to_string(options.threads));
  return options.step * std::min({info.spacing[0], info.spacing[1], info.spacing[2]});
}

}  // namespace

BrickRenderer::BrickRenderer(const Brick& brick, const VolumeInfo& info, const TransferFunction& tf,
                             const RenderOptions& options) {
  const double start = now(), cpu_start = cpu_now();
  const double dt = checked_step(options, info);
  const double min_spacing = std::min({info.spacing[0], info.spacing[1], info.spacing[2]});
  const double unit = tf.opacity_unit > 0 ? tf.opacity_unit : min_spacing;
  state_ = std::make_unique<State>(brick, info, tf, options, dt, unit);
  state_->prepare_seconds = now() - start;
  state_->prepare_cpu_seconds = cpu_now() - cpu_start;
}

BrickRenderer::~BrickRenderer() = default;
BrickRenderer::BrickRenderer(BrickRenderer&&) noexcept = default;
BrickRenderer& BrickRenderer::operator=(BrickRenderer&&) noexcept = default;

std::int64_t BrickRenderer::bytes() const {
  return state_->brick->voxels.bytes() +
         static_cast<std::int64_t>(state_->blocks.transparent.size() + state_->blocks.distance.size());
}

double BrickRenderer::prepare_seconds() const { return state_->prepare_seconds; }
double BrickRenderer::prepare_cpu_seconds() const { return state_->prepare_cpu_seconds; }

Image<RGBA32> BrickRenderer::render(const Camera& camera, RenderStats* stats) const {
  const double start = now(), cpu_start = cpu_now();
  const State& s = *state_;
  Image<RGBA32> image(camera.width, camera.height);
  RenderStats local;
  local.threads = s.options.threads;
  local.brick_bytes = bytes();
  if (s.active) {
    View view;
    view.brick = s.brick;
    view.table = &s.table;
    view.blocks = &s.blocks;
    view.light = &s.light;
    view.camera = &camera;
    view.frame = VolumeFrame{s.info.dims, s.info.spacing};
    view.volume_dims = s.info.dims;
    view.dt = s.dt;
    view.termination = s.options.termination;
    // Gradients of stored values, turned into gradients of values per world unit.
    const double slope = s.brick->voxels.scaling().slope;
    for (int a = 0; a < 3; ++a) view.inv_spacing[a] = static_cast<float>(slope / s.info.spacing[a]);
    local.rect = projected_rect(s.brick->owned, camera, view.frame);
    const Rect rect = local.rect;
    const std::int64_t tiles_x = (rect.width() + kTile - 1) / kTile, tiles_y = (rect.height() + kTile - 1) / kTile;
    const std::int64_t tiles = rect.area() > 0 ? tiles_x * tiles_y : 0;
    std::int64_t rays = 0, samples = 0, shaded = 0, skipped_empty = 0, skipped_terminated = 0;
#pragma omp parallel for schedule(dynamic) num_threads(s.options.threads) \
    reduction(+ : rays, samples, shaded, skipped_empty, skipped_terminated) if (s.options.threads > 1)
    for (std::int64_t t = 0; t < tiles; ++t) {
      const std::int64_t x0 = rect.x0 + (t % tiles_x) * kTile, y0 = rect.y0 + (t / tiles_x) * kTile;
      const Rect tile{x0, y0, std::min(x0 + kTile, rect.x1), std::min(y0 + kTile, rect.y1)};
      Counts counts;
      s.brick->voxels.visit([&](auto voxels) {
        if (s.shade) cast_tile<true>(view, voxels.data(), tile, image, counts);
        else cast_tile<false>(view, voxels.data(), tile, image, counts);
      });
      rays += counts.rays;
      samples += counts.samples;
      shaded += counts.shaded;
      skipped_empty += counts.skipped_empty;
      skipped_terminated += counts.skipped_terminated;
    }
    local.rays = rays;
    local.samples = samples;
    local.shaded = shaded;
    local.skipped_empty = skipped_empty;
    local.skipped_terminated = skipped_terminated;
  }
  local.seconds = now() - start;
  local.cpu_seconds = cpu_now() - cpu_start;
  if (stats) *stats = local;
  return image;
}

Image<RGBA32> render_brick(const Brick& brick, const VolumeInfo& info, const TransferFunction& tf,
                           const Camera& camera, const RenderOptions& options, RenderStats* stats) {
  const BrickRenderer renderer(brick, info, tf, options);
  Image<RGBA32> image = renderer.render(camera, stats);
  if (stats) {
    stats->seconds += renderer.prepare_seconds();
    stats->prepare_seconds = renderer.prepare_seconds();
    stats->cpu_seconds += renderer.prepare_cpu_seconds();
  }
  return image;
}

Image<RGBA32> render_volume(const Volume& volume, const TransferFunction& tf, const Camera& camera,
                            const RenderOptions& options, RenderStats* stats) {
  const KdTree tree = KdTree::build(volume.dims, 1, volume.spacing);
  const Brick brick = extract_brick(volume, tree.brick(0));
  return render_brick(brick, volume_info(volume), tf, camera, options, stats);
}

std::vector<int> visibility_order(const KdTree& tree, const Camera& camera, const VolumeFrame& frame) {
  if (camera.perspective) return tree.order_for_eye(frame.to_voxel(camera.position));
  return tree.order_for_direction(frame.direction_to_voxel(camera.forward));
}

}  // namespace sortlast
