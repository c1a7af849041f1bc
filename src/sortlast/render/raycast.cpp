#include "sortlast/render/raycast.hpp"

#include "sortlast/base/clock.hpp"

#include <algorithm>
#include <cmath>
#include <ctime>
#include <limits>
#include <mutex>
#include <optional>
#include <string>
#include <stdexcept>
#include <type_traits>

#include "sortlast/render/raycast_simd.hpp"
#include "sortlast/render/raycast_steps.hpp"

namespace sortlast {

using namespace raycast;

namespace {

// The gradient of the scalar renderer's sample at fractions f of its cell, whose corner
// gradients are `grad`: trilinear in them, in value units per world unit (view.inv_spacing).
inline void world_gradient(const View& view, const float grad[8][3], const float f[3], float gv[3]) {
  const float fx = f[0], fy = f[1], fz = f[2];
  for (int ch = 0; ch < 3; ++ch) {
    const float g00 = grad[0][ch] + fx * (grad[1][ch] - grad[0][ch]);
    const float g10 = grad[2][ch] + fx * (grad[3][ch] - grad[2][ch]);
    const float g01 = grad[4][ch] + fx * (grad[5][ch] - grad[4][ch]);
    const float g11 = grad[6][ch] + fx * (grad[7][ch] - grad[6][ch]);
    const float h0 = g00 + fy * (g10 - g00), h1 = g01 + fy * (g11 - g01);
    gv[ch] = (h0 + fz * (h1 - h0)) * view.inv_spacing[ch];
  }
}

// The shade step of the scalar renderer: the colour (r, g, b) of a sample of gradient `gv`
// (world units), lit by the headlight `l`.
inline void shade_scalar(const View& view, const float gv[3], const float l[3], float& r, float& g, float& b) {
  const Lighting& light = *view.light;
  const float len2 = gv[0] * gv[0] + gv[1] * gv[1] + gv[2] * gv[2];
  float factor = light.ambient + light.diffuse, spec = 0;
  if (len2 > 1e-12f) {
    const float ndotl = std::fabs(gv[0] * l[0] + gv[1] * l[1] + gv[2] * l[2]) / std::sqrt(len2);
    factor = light.ambient + light.diffuse * ndotl;
    const auto si = static_cast<std::size_t>(std::min(ndotl, 1.0f) * (Lighting::kSpecularEntries - 1) + 0.5f);
    spec = light.specular[si];
  }
  r = std::min(1.0f, r * factor + spec);
  g = std::min(1.0f, g * factor + spec);
  b = std::min(1.0f, b * factor + spec);
}

// The gradient opacity step of the scalar renderer: a full step's opacity for a sample of
// gradient `gv` (world units) and opacity `unit_alpha` per unit, scaled by the gradient
// factor; `kappa` gets its extinction (for a shorter final step).
inline float gradient_scaled_alpha(const View& view, const float gv[3], float unit_alpha, float& kappa) {
  const GradientOpacity& go = *view.gradient_opacity;
  const float magnitude = std::sqrt(gv[0] * gv[0] + gv[1] * gv[1] + gv[2] * gv[2]);
  const double k = go.kappa(unit_alpha, go.factor(magnitude));
  kappa = static_cast<float>(k);
  return static_cast<float>(-std::expm1(-k * view.dt));
}

// One sample of the scalar renderer: its cell (stored coordinates and the index of its voxel
// (0, 0, 0)), its fractions within the cell and its trilinear value.
struct ScalarSample {
  std::int64_t cell[3], base;
  float f[3];
  float value;
};

// The cell whose corner values the scalar renderer's samples share while they stay in it.
struct CornerCache {
  std::int64_t cell = -1;  // the index of its voxel (0, 0, 0), -1 for none yet
  float value[8] = {};     // corner j at offset (j & 1, j >> 1 & 1, j >> 2 & 1)
};

// The sample step of the scalar renderer (the mirror of sample_lanes): sample k of `ray` from
// the brick's stored voxels `vox`, reading its cell's corners into `corners` when it is not the
// cell they hold.
template <StoredVoxel T>
inline ScalarSample sample_scalar(const View& view, const T* vox, const Ray& ray, std::int64_t k, CornerCache& corners) {
  const std::int64_t nx = view.brick->dims[0], nxy = view.brick->dims[0] * view.brick->dims[1];
  const double t = ray.t0 + static_cast<double>(k) * view.dt;
  ScalarSample s;
  for (int a = 0; a < 3; ++a) {
    const double q = ray.o[a] + t * ray.d[a] - view.org[a];
    s.cell[a] = static_cast<std::int64_t>(q);
    s.f[a] = static_cast<float>(q - static_cast<double>(s.cell[a]));
  }
  s.base = s.cell[0] + nx * s.cell[1] + nxy * s.cell[2];
  float* c = corners.value;
  if (s.base != corners.cell) {
    const std::int64_t at[8] = {0, 1, nx, nx + 1, nxy, nxy + 1, nxy + nx, nxy + nx + 1};
    for (int j = 0; j < 8; ++j) c[j] = static_cast<float>(vox[s.base + at[j]]);
    corners.cell = s.base;
  }
  const float fx = s.f[0], fy = s.f[1], fz = s.f[2];
  const float c00 = c[0] + fx * (c[1] - c[0]), c10 = c[2] + fx * (c[3] - c[2]);
  const float c01 = c[4] + fx * (c[5] - c[4]), c11 = c[6] + fx * (c[7] - c[6]);
  const float c0 = c00 + fy * (c10 - c00), c1 = c01 + fy * (c11 - c01);
  s.value = c0 + fz * (c1 - c0);
  return s;
}

// A ray's premultiplied colour and opacity so far, in the scalar renderer.
struct ScalarAccumulator {
  float r = 0, g = 0, b = 0, a = 0;
};

// The accumulate step of the scalar renderer (the mirror of accumulate): a sample of opacity
// `alpha` and colour (r, g, b) added front to back; true when the ray's opacity reaches the
// termination there.
inline bool accumulate_scalar(const View& view, float alpha, float r, float g, float b, ScalarAccumulator& acc) {
  const float w = (1.0f - acc.a) * alpha;
  acc.r += w * r;
  acc.g += w * g;
  acc.b += w * b;
  acc.a += w;
  return acc.a >= view.termination;
}

// One ray of the scalar renderer, one sample at a time: block skipper, sample, transfer lookup,
// gradient (when shaded or with gradient opacity), shade, gradient opacity, accumulate. Writes
// its pixel when it gathered any opacity; `vox` is the brick's stored voxels.
template <bool Shade, bool ByGradient, StoredVoxel T>
void cast_ray_scalar(const View& view, const T* vox, const Ray& ray, RGBA32& pixel, RayCounts& n) {
  const Table& table = *view.table;
  CornerCache corners;
  std::int64_t cached_cell = -1;  // the cell whose corner gradients `grad` holds
  float grad[8][3] = {};
  ScalarAccumulator acc;
  bool done = false;
  for (std::int64_t k = ray.k_begin; k <= ray.k_end && !done;) {
    const Run run = next_run(view, ray, k, n.skipped_empty);
    for (k = run.first; k <= run.last; ++k) {
      ++n.samples;
      const ScalarSample s = sample_scalar(view, vox, ray, k, corners);
      if constexpr (std::is_floating_point_v<T>)
        if (std::isnan(s.value)) continue;  // a non-finite voxel among the corners: transparent
      const auto entry = static_cast<std::size_t>(table.index(s.value));
      const TableEntry& e = table.lookup[entry];
      float a = e.alpha, kappa = e.kappa;
      if (a <= 0.0f) continue;
      ++n.shaded;
      float r = e.r, g = e.g, b = e.b;
      if constexpr (Shade || ByGradient) {
        if (s.base != cached_cell) {
          cell_gradients(*view.brick, vox, view.volume_dims, s.cell, grad);
          cached_cell = s.base;
        }
        float gv[3];
        world_gradient(view, grad, s.f, gv);
        if constexpr (Shade) shade_scalar(view, gv, ray.light, r, g, b);
        if constexpr (ByGradient) a = gradient_scaled_alpha(view, gv, table.unit_alpha[entry], kappa);
      }
      if (k == ray.k_last) a = last_step_alpha(view, ray, kappa);
      if (accumulate_scalar(view, a, r, g, b, acc)) {
        n.skipped_terminated += ray.k_end - k;
        done = true;
        break;
      }
    }
  }
  if (acc.a > 0.0f) pixel = RGBA32{{acc.r, acc.g, acc.b, acc.a}};
}

// The scalar renderer, kept as the oracle of the SIMD one: casts the rays of the pixels of
// `tile` into `image` (ray interval, then cast_ray_scalar), adding what it did to `counts`;
// `vox` is the brick's stored voxels.
template <bool Shade, bool ByGradient, StoredVoxel T>
void cast_tile_scalar(const View& view, const T* vox, const Rect& tile, Image<RGBA32>& image, RayCounts& counts) {
  RayCounts n;
  for (std::int64_t py = tile.y0; py < tile.y1; ++py) {
    RGBA32* row = image.data() + py * image.width();
    for (std::int64_t px = tile.x0; px < tile.x1; ++px) {
      Ray ray;
      if (!ray_interval(view, px, py, ray)) continue;
      ++n.rays;
      cast_ray_scalar<Shade, ByGradient>(view, vox, ray, row[px], n);
    }
  }
  counts += n;
}

// cast_tile_scalar for the brick's voxel type, shaded or not, with gradient opacity or not
// (view.gradient_opacity): one instantiation each, so that neither costs a test per sample.
void cast_tile_scalar_for(const View& view, bool shade, const Rect& tile, Image<RGBA32>& image, RayCounts& counts) {
  const bool gradient_opacity = view.gradient_opacity != nullptr;
  view.brick->voxels.visit([&](auto voxels) {
    const auto* vox = voxels.data();
    if (shade && gradient_opacity) cast_tile_scalar<true, true>(view, vox, tile, image, counts);
    else if (shade) cast_tile_scalar<true, false>(view, vox, tile, image, counts);
    else if (gradient_opacity) cast_tile_scalar<false, true>(view, vox, tile, image, counts);
    else cast_tile_scalar<false, false>(view, vox, tile, image, counts);
  });
}

// The threads' ray counters merge as RayCounts do.
#pragma omp declare reduction(add_counts : RayCounts : omp_out += omp_in)


// The part of the brick's owned box, [lo, hi], that the faces of a clip box among the clip
// planes leave (lo > hi on some axis when none, or when one plane clips the whole box away),
// and the planes as the view holds them.
struct KeptBox {
  double lo[3], hi[3];
  double clip[kMaxClipPlanes][4] = {};
  int clip_count = 0;

  KeptBox(const Box3& owned, const std::vector<std::array<double, 4>>& planes) {
    for (int a = 0; a < 3; ++a) {
      lo[a] = static_cast<double>(owned.lo[a]);
      hi[a] = static_cast<double>(owned.hi[a]);
    }
    clip_count = static_cast<int>(std::min<std::size_t>(planes.size(), kMaxClipPlanes));
    for (int p = 0; p < clip_count; ++p)
      for (int c = 0; c < 4; ++c) clip[p][c] = planes[static_cast<std::size_t>(p)][static_cast<std::size_t>(c)];
    if (box_clipped_away(lo, hi, clip, clip_count)) hi[0] = lo[0] - 1;
    clip_box_by_axis_planes(lo, hi, clip, clip_count);
  }

  bool empty() const { return !(lo[0] <= hi[0] && lo[1] <= hi[1] && lo[2] <= hi[2]); }
};

}  // namespace

struct BrickRenderer::State {
  const Brick* brick;
  VolumeInfo info;
  RenderOptions options;
  KeptBox kept;  // what the clip planes leave of the owned box
  bool active;   // the brick owns samples that the clip planes keep
  double dt;
  bool shade;
  Table table;
  BlockGrid blocks;
  Lighting light;
  std::optional<GradientOpacity> gradient_opacity;
  VoxelRecords records;  // for the SIMD renderer's shading, when they are exact (see raycast_steps.hpp)
  std::vector<HullBox> hull;  // the occupied hull, for the SIMD renderer's skipping
  std::vector<ProjectedBox> projected;  // the hull as the current frame's camera sees it
  std::mutex hull_mutex;                // held while `projected` is in use
  double prepare_seconds = 0, prepare_cpu_seconds = 0;

  State(const Brick& b, const VolumeInfo& i, const TransferFunction& tf, const RenderOptions& o, double d,
        double unit)
      : brick(&b),
        info(i),
        options(o),
        kept(b.owned, o.clip_planes),
        active(!b.owned.empty() && b.voxel_count() > 0 && !kept.empty()),
        dt(d),
        shade(tf.shading.enabled),
        table(tf, i, d, unit, o.table_entries, b.voxels.scaling(), o.value_range),
        blocks(b, table, o.skip_empty_space && active),
        light(tf.shading),
        gradient_opacity(o.gradient_opacity.empty() ? std::nullopt
                                                    : std::optional<GradientOpacity>(std::in_place, o.gradient_opacity, d, unit)),
        records((shade || gradient_opacity) && active && o.renderer == Renderer::simd && o.voxel_records &&
                        simd_can_cast(b)
                    ? VoxelRecords(b, i.dims)
                    : VoxelRecords()),
        hull(o.renderer == Renderer::simd ? raycast::hull_boxes(blocks) : std::vector<HullBox>()) {
    drop_clipped_boxes(hull, b.owned, kept.clip, kept.clip_count);
  }
};

namespace {

bool all_finite(const auto& numbers) {
  return std::all_of(numbers.begin(), numbers.end(), [](double x) { return std::isfinite(x); });
}

// Throw std::invalid_argument naming the option when the gradient opacity, the clip planes or
// the value range are not as RenderOptions says.
void check_gradient_opacity(const std::vector<std::array<double, 2>>& points) {
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!all_finite(points[i]) || points[i][0] < 0 || points[i][1] < 0 || points[i][1] > 1)
      throw std::invalid_argument("gradient opacity: point " + std::to_string(i) +
                                  " needs a finite gradient >= 0 and an opacity factor in [0, 1]");
    if (i > 0 && !(points[i][0] > points[i - 1][0]))
      throw std::invalid_argument("gradient opacity: the gradients of the points must increase");
  }
}

void check_clip_planes(const std::vector<std::array<double, 4>>& planes) {
  if (planes.size() > static_cast<std::size_t>(kMaxClipPlanes))
    throw std::invalid_argument("clip planes: at most " + std::to_string(kMaxClipPlanes) + ", not " +
                                std::to_string(planes.size()));
  for (const auto& plane : planes)
    if (!all_finite(plane) || (plane[0] == 0 && plane[1] == 0 && plane[2] == 0))
      throw std::invalid_argument("clip planes: each needs a finite non-zero normal and a finite distance");
}

void check_value_range(const std::optional<std::array<double, 2>>& range) {
  if (range && (!all_finite(*range) || !((*range)[0] < (*range)[1])))
    throw std::invalid_argument("value range: needs finite lo < hi");
}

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

Renderer parse_renderer(const std::string& text) {
  if (text == "scalar") return Renderer::scalar;
  if (text == "simd") return Renderer::simd;
  throw std::invalid_argument("unknown renderer '" + text + "' (scalar or simd)");
}

BrickRenderer::BrickRenderer(const Brick& brick, const VolumeInfo& info, const TransferFunction& tf,
                             const RenderOptions& options) {
  const double start = seconds_now(), cpu_start = process_cpu_seconds();
  const double dt = checked_step(options, info);
  check_gradient_opacity(options.gradient_opacity);
  check_clip_planes(options.clip_planes);
  check_value_range(options.value_range);
  const double min_spacing = std::min({info.spacing[0], info.spacing[1], info.spacing[2]});
  const double unit = tf.opacity_unit > 0 ? tf.opacity_unit : min_spacing;
  state_ = std::make_unique<State>(brick, info, tf, options, dt, unit);
  state_->prepare_seconds = seconds_now() - start;
  state_->prepare_cpu_seconds = process_cpu_seconds() - cpu_start;
}

BrickRenderer::~BrickRenderer() = default;
BrickRenderer::BrickRenderer(BrickRenderer&&) noexcept = default;
BrickRenderer& BrickRenderer::operator=(BrickRenderer&&) noexcept = default;

std::int64_t BrickRenderer::bytes() const {
  return state_->brick->voxels.bytes() +
         static_cast<std::int64_t>(state_->blocks.transparent.size() + state_->blocks.distance.size()) +
         state_->records.bytes() + hull_boxes() * static_cast<std::int64_t>(sizeof(HullBox));
}

std::int64_t BrickRenderer::hull_boxes() const {
  static_assert(sizeof(HullBox) == 16, "bytes() and its documentation count 16 bytes a hull box");
  return static_cast<std::int64_t>(state_->hull.size());
}

double BrickRenderer::prepare_seconds() const { return state_->prepare_seconds; }
double BrickRenderer::prepare_cpu_seconds() const { return state_->prepare_cpu_seconds; }

void BrickRenderer::set_threads(int threads) {
  RenderOptions options = state_->options;
  options.threads = threads;
  (void)checked_step(options, state_->info);
  state_->options.threads = threads;
}

int BrickRenderer::threads() const { return state_->options.threads; }

Image<RGBA32> BrickRenderer::render(const Camera& camera, RenderStats* stats) const {
  Image<RGBA32> image;
  render_into(camera, image, stats);
  return image;
}

void BrickRenderer::render_into(const Camera& camera, Image<RGBA32>& image, RenderStats* stats) const {
  const double start = seconds_now(), cpu_start = process_cpu_seconds();
  const State& s = *state_;
  if (image.width() != camera.width || image.height() != camera.height) image = Image<RGBA32>(camera.width, camera.height);
  RenderStats local;
  local.threads = s.options.threads;
  local.brick_bytes = bytes();
  if (s.active) {
    View view;
    view.brick = s.brick;
    view.table = &s.table;
    view.blocks = &s.blocks;
    view.light = &s.light;
    view.records = &s.records;
    view.camera = &camera;
    view.frame = VolumeFrame{s.info.dims, s.info.spacing};
    view.volume_dims = s.info.dims;
    view.dt = s.dt;
    view.termination = s.options.termination;
    view.gradient_opacity = s.gradient_opacity ? &*s.gradient_opacity : nullptr;
    view.clip_count = s.kept.clip_count;
    std::copy(&s.kept.clip[0][0], &s.kept.clip[0][0] + 4 * kMaxClipPlanes, &view.clip[0][0]);
    // Gradients of stored values, turned into gradients of values per world unit.
    const double slope = s.brick->voxels.scaling().slope;
    for (int a = 0; a < 3; ++a) view.inv_spacing[a] = static_cast<float>(slope / s.info.spacing[a]);
    local.rect = projected_pixels(s.kept.lo, s.kept.hi, camera, view.frame);
    const Rect rect = local.rect;
    const std::int64_t tiles_x = (rect.width() + kTile - 1) / kTile, tiles_y = (rect.height() + kTile - 1) / kTile;
    const std::int64_t tiles = rect.area() > 0 ? tiles_x * tiles_y : 0;
    view.set_boxes();
    view.simd_fault = simd_fault_for_testing();
    const bool simd = s.options.renderer == Renderer::simd && simd_can_cast(*s.brick);
    // The hull as this camera sees it, in the renderer's own buffer (no allocation a frame once
    // it has grown; the lock keeps two frames of one renderer from sharing it).
    std::unique_lock<std::mutex> hull_lock(state_->hull_mutex, std::defer_lock);
    if (simd && !s.blocks.distance.empty()) {
      hull_lock.lock();
      project_hull(s.hull, s.brick->owned, camera, view.frame, state_->projected);
      view.hull = &s.projected;
    }
    RayCounts counts;
#pragma omp parallel for schedule(dynamic) num_threads(s.options.threads) reduction(add_counts : counts) \
    if (s.options.threads > 1)
    for (std::int64_t t = 0; t < tiles; ++t) {
      const std::int64_t x0 = rect.x0 + (t % tiles_x) * kTile, y0 = rect.y0 + (t / tiles_x) * kTile;
      const Rect tile{x0, y0, std::min(x0 + kTile, rect.x1), std::min(y0 + kTile, rect.y1)};
      if (simd) {
        cast_tile_simd(view, s.shade, tile, image, counts);
      } else {
        cast_tile_scalar_for(view, s.shade, tile, image, counts);
      }
    }
    static_cast<RayCounts&>(local) = counts;
    local.renderer = simd ? simd_target_name() : "scalar";
  }
  local.seconds = seconds_now() - start;
  local.cpu_seconds = process_cpu_seconds() - cpu_start;
  if (stats) *stats = local;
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
