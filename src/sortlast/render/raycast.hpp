// Ray casting of one brick into a full-size subimage of premultiplied RGBA32 pixels.
//
// Every ray samples one global lattice, t_k = t0 + k * dt, where t0 is where the ray enters the
// whole volume's domain (independent of the brick), and a sample is taken by the one brick
// whose half-open box [lo, hi) holds its position. Compositing the bricks' subimages with
// "over" front to back therefore gives the image of the whole volume for any number of bricks
// (up to rounding and early ray termination at `termination` opacity). Each ray is clipped once
// to the run of lattice samples the brick owns, so no sample tests ownership.
//
// Memory: the brick's voxels in their compact type (1 byte a voxel for uint8 files, 2 for
// 16-bit ones, 4 for everything else, see VoxelArray) plus one byte per 4^3 block for empty-space
// skipping. The samples interpolate the stored values and look the transfer function up through
// the file's scaling, so a scaled file needs no float copy. The gradient is central differences,
// one-sided at the volume's faces, of the voxels and the ghost layers: computed on the fly, or
// (the SIMD renderer, shaded or with gradient opacity, integer voxels) once per brick into 8
// bytes a voxel. Clip planes cut each ray's run of owned samples once, like the brick's box:
// the samples kept stay on the lattice, so a clipped image is the unclipped one with samples
// left out.
//
// Threads: the rays of the brick's projected rectangle are cast in 32x32 tiles handed out
// dynamically to OpenMP threads; every pixel is computed by one thread with the same arithmetic,
// so the image does not depend on the thread count.
#pragma once

#include <array>
#include <cstdint>
#include <iterator>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "sortlast/image/image.hpp"
#include "sortlast/partition/brick.hpp"
#include "sortlast/render/camera.hpp"
#include "sortlast/render/transfer_function.hpp"

namespace sortlast {

// How the samples are computed: one at a time (the oracle), or in SIMD packets of samples along
// a ray, on the widest instruction set the CPU has (chosen at run time). Both give the same
// image within 1/255.
enum class Renderer { scalar, simd };

// "scalar" or "simd"; throws std::invalid_argument naming `text` otherwise.
Renderer parse_renderer(const std::string& text);

struct RenderOptions {
  double step = 0.5;             // sample distance, as a fraction of the smallest voxel spacing
  float termination = 0.999f;    // a ray stops once its opacity in this brick reaches this
  int table_entries = 4096;      // transfer function lookup table size over [min, max]
  bool skip_empty_space = true;  // skip blocks of 4^3 cells that are wholly transparent (the
                                 // image is the same either way, only faster: bit for bit for
                                 // scalar, within float rounding for simd)
  int threads = 1;               // OpenMP threads casting rays (1..kMaxRenderThreads)
  Renderer renderer = Renderer::simd;
  bool voxel_records = true;     // SIMD, shaded or gradient opacity: sample records of each voxel with its gradient,
                                 // made once per brick (8 bytes a voxel, integer voxels only),
                                 // instead of computing gradients per sample; the same image
                                 // either way, only faster and bigger
  // Gradient opacity: points (g, f), g strictly increasing and >= 0, f in [0, 1]. A sample's
  // opacity per opacity_unit (the transfer function's) is multiplied by the piecewise-linear
  // f(|gradient|), constant beyond the end points, before the step correction: the step's
  // opacity is 1 - (1 - f a)^(step / unit). |gradient| is in the volume's value units (after a
  // file's scaling) per world unit. Empty: off (f = 1), and no cost.
  std::vector<std::array<double, 2>> gradient_opacity;
  // Clip planes in voxel coordinates, (nx, ny, nz, d): only samples at positions v with
  // n . v <= d on every plane are taken (at most kMaxClipPlanes; a box is six). The samples
  // kept stay where they are; a brick wholly outside casts no ray.
  std::vector<std::array<double, 4>> clip_planes;
  // The [lo, hi] a "normalized" transfer function spans (lo < hi), instead of the volume's
  // [min, max]; values beyond it take the end points' colour and opacity. No effect on a
  // transfer function in value units.
  std::optional<std::array<double, 2>> value_range;
};

inline constexpr int kMaxRenderThreads = 1024;
inline constexpr int kMaxClipPlanes = 12;

// What a brick's rays did, the one list of the ray counters: the casters add to one, the
// threads' sets merge with +=, and kRayCounters names every field for whoever reports them.
struct RayCounts {
  std::int64_t rays = 0;      // rays cast (pixels inside the brick's projected rectangle)
  std::int64_t samples = 0;   // samples interpolated inside the brick
  std::int64_t shaded = 0;    // of those, samples with non-zero opacity in the transfer table
                              // (coloured and shaded; before any gradient opacity factor)
  std::int64_t skipped_empty = 0;       // owned lattice samples jumped over in transparent blocks
  std::int64_t skipped_hull = 0;        // of those, the samples the SIMD renderer left out before
                                        // and after the occupied hull, and of rays it missed (0 for scalar)
  std::int64_t skipped_terminated = 0;  // owned lattice samples after early ray termination
  std::int64_t lanes = 0;     // SIMD lanes of the packets sampled: samples plus the lanes past the
                              // ray's end, past termination or in transparent blocks (0 for scalar)

  // Adds every counter of `c` to this one's; returns this.
  RayCounts& operator+=(const RayCounts& c);
};

// One counter of RayCounts: its name in reports (the field's own name) and the field.
struct RayCounter {
  const char* name;
  std::int64_t RayCounts::*field;
};

// Every field of RayCounts, in declaration order (checked by the compiler against the struct's size).
inline constexpr RayCounter kRayCounters[] = {
    {"rays", &RayCounts::rays},
    {"samples", &RayCounts::samples},
    {"shaded", &RayCounts::shaded},
    {"skipped_empty", &RayCounts::skipped_empty},
    {"skipped_hull", &RayCounts::skipped_hull},
    {"skipped_terminated", &RayCounts::skipped_terminated},
    {"lanes", &RayCounts::lanes},
};
static_assert(sizeof(RayCounts) == std::size(kRayCounters) * sizeof(std::int64_t),
              "kRayCounters lists every field of RayCounts");

inline RayCounts& RayCounts::operator+=(const RayCounts& c) {
  for (const RayCounter& counter : kRayCounters) this->*counter.field += c.*counter.field;
  return *this;
}

// A view's counters (RayCounts: rays, samples, ...) and what else it measured.
struct RenderStats : RayCounts {
  const char* renderer = "scalar";  // "scalar", or the SIMD target that cast the rays ("AVX2")
  Rect rect;                  // the pixels rays were cast for
  int threads = 1;            // threads that cast them
  std::int64_t brick_bytes = 0;  // the brick's voxels and the renderer's per-brick structures
  double seconds = 0;
  double prepare_seconds = 0; // of `seconds`, building the tables and blocks (render_brick only)
  double cpu_seconds = 0;     // CPU time of the process (all threads) meanwhile: on a shared
                              // machine, seconds - cpu_seconds / threads is time spent waiting

  // Samples interpolated per second of `seconds` (0 before any time passed).
  double samples_per_second() const { return seconds > 0 ? static_cast<double>(samples) / seconds : 0.0; }
};

// A brick made ready to render with one transfer function: its lookup tables and empty-space
// blocks are built once and reused by every view (frames of an orbit). Holds a reference to the
// brick, which must outlive it. Throws std::invalid_argument for a step, table size or thread
// count out of range, or a gradient opacity, clip plane or value range that RenderOptions rules out.
class BrickRenderer {
 public:
  BrickRenderer(const Brick& brick, const VolumeInfo& info, const TransferFunction& tf,
                const RenderOptions& options = {});
  ~BrickRenderer();
  BrickRenderer(BrickRenderer&&) noexcept;
  BrickRenderer& operator=(BrickRenderer&&) noexcept;

  // The brick's subimage for `camera` (see render_brick); `stats` (optional) gets this view's
  // counts and time (the preparation not included).
  Image<RGBA32> render(const Camera& camera, RenderStats* stats = nullptr) const;
  // The same into `image`, which must be blank (all zero) when it has the camera's size and is
  // replaced by a blank image of that size otherwise: frames of one size reuse one buffer. Only
  // the pixels of stats->rect (the brick's projected rectangle) are written.
  void render_into(const Camera& camera, Image<RGBA32>& image, RenderStats* stats = nullptr) const;

  // Casts the rays of later frames with `threads` threads (1..kMaxRenderThreads; the tables are
  // kept). Throws std::invalid_argument otherwise, leaving the count as it was.
  void set_threads(int threads);
  int threads() const;

  // Bytes this brick takes while rendering: its voxels plus the renderer's per-brick structures.
  std::int64_t bytes() const;
  // The boxes of the occupied hull the SIMD renderer skips outside of (runs of blocks that are not
  // transparent along x, 16 bytes each in bytes(); none for the scalar renderer).
  std::int64_t hull_boxes() const;
  // Seconds (wall, and CPU of the process) the constructor spent building the tables and blocks.
  double prepare_seconds() const;
  double prepare_cpu_seconds() const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

// Renders `brick` of the volume described by `info` through `tf` as seen by `camera`, into an
// image of camera.width x camera.height; pixels no sample of this brick reaches stay blank.
// Throws std::invalid_argument for options that BrickRenderer rejects.
Image<RGBA32> render_brick(const Brick& brick, const VolumeInfo& info, const TransferFunction& tf,
                           const Camera& camera, const RenderOptions& options = {},
                           RenderStats* stats = nullptr);

// Renders the whole of `volume` as one brick (the P = 1 reference).
Image<RGBA32> render_volume(const Volume& volume, const TransferFunction& tf, const Camera& camera,
                            const RenderOptions& options = {}, RenderStats* stats = nullptr);

// The bricks' visibility order (front to back) for `camera` on a volume of `frame`.
std::vector<int> visibility_order(const KdTree& tree, const Camera& camera, const VolumeFrame& frame);

}  // namespace sortlast
