// sortlast's public C++ rendering API: sort-last volume rendering on the caller's MPI
// communicator, of a named volume or file (each rank reading its own k-d brick) or of the
// caller's own bricks (each rank's block of a domain decomposition, no ghost layer needed).
//
// A Renderer is made collectively, once; every render() is collective and returns the frame on
// the root rank (or leaves each rank its piece). The caller's bricks must tile the global volume
// (no overlap, no hole); the library exchanges the voxels each brick's neighbours need with them,
// so the image has no seams, and orders the bricks for each view from their boxes. Errors are
// sortlast::api::Error exceptions with one message, the same on every rank.
#pragma once

#include <mpi.h>

#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "sortlast/sortlast.hpp"

namespace sortlast::api {

// The voxel types of the caller's bricks, and the one list of them (in enumerator order) with
// their names, which are NumPy's dtype names; C's sl_voxel_type is checked against it.
enum class VoxelType { uint8, int8, uint16, int16, float32 };
std::span<const VoxelType> voxel_types();
std::string_view voxel_type_name(VoxelType type);  // "uint8", ...; throws Error for another value

// A box of voxels: [lo, hi) half-open global voxel indices per axis (x, y, z).
struct Box {
  std::array<std::int64_t, 3> lo{0, 0, 0}, hi{0, 0, 0};
};

// This rank's brick of the caller's decomposition. `voxels` points at the voxels of `box` grown
// by `ghost` layers on every side (clipped to the volume), x fastest, then y, then z; it is read
// when the Renderer is made and by every update(), never written or kept beyond. A rank that
// holds nothing gives an empty box (and may give a null pointer).
struct BrickSource {
  const void* voxels = nullptr;
  VoxelType type = VoxelType::float32;
  Box box;
  std::array<std::int64_t, 3> global_dims{0, 0, 0};
  std::array<double, 3> spacing{1, 1, 1};
  int ghost = 0;
};

// A named volume (ct-head, mri-head, brainsmall, found in `data_dir`, else $SORTLAST_DATA), a
// synthetic one (sphere:64, marschner-lobb:64, cube) or a file path, as `sortlast render --volume`.
struct VolumeSource {
  std::string volume;
  std::string data_dir;
  // How far the frames' rays will run along the volume's x, y and z axes: for each, the largest
  // |component| of the unit view directions (an orbit about z at elevations within 30 degrees:
  // {1, 1, 0.5}). The k-d bricks are cut on the planes the rays cross least, so that each ray
  // stays in fewer bricks. All zero (unknown): the longest axis, as sortlast render's one view.
  std::array<double, 3> rays_along = {0, 0, 0};
  std::string array = {};  // a .vti file's point data array (empty: its active scalars, else its first)
};

// One control point of a transfer function: at `value` (in the volume's units) the colour r, g,
// b and the opacity per smallest voxel spacing of ray length, each 0..1. Linear in between.
struct TransferPoint {
  double value = 0, r = 1, g = 1, b = 1, opacity = 0;
};

// How a Renderer renders. `transfer_points`, when not empty, replace `transfer`. The compositing
// fields (method, parts, background, remainder, radix, wire, rounding) mean what those of Options
// mean. Every field but the size and the transfer function is a row of settings_table(), which
// gives its help and checks; `sortlast render` and `sortlast view` take the same rows as flags,
// C takes them by name (sl_renderer_set) and Python as keyword arguments.
struct RenderSettings {
  std::int64_t width = 768, height = 768;    // 1..16384 each
  std::string transfer = "ct-skin";          // a preset (ct-skin, ct-bone, mri, cube), JSON text or a file
  std::vector<TransferPoint> transfer_points;
  bool shading = true;                       // headlight shading, for transfer_points
  std::string method = "radixk-auto";        // a compositing method, as in Options
  int threads = 0;                           // ray-casting threads per rank (0..1024); 0: the rank's share of its node
  double step = 0.5;                         // sample distance, fraction of the smallest spacing
  double termination = 0.999;                // a ray stops in a brick once its opacity there reaches this
  std::string renderer = "simd";             // simd or scalar (the reference)
  bool compact_memory = false;               // no per-voxel gradient records (slower, 8 B a voxel smaller)
  std::string split = "views";               // how a volume the ranks read is cut: views or longest
  std::string format = "rgba32";             // the pixel format while compositing
  bool skip_empty_ranks = true;              // ranks with nothing to show sit compositing out
  std::vector<double> background = {};       // empty, or premultiplied r, g, b, opacity (0..1) behind the frame
  std::string parts = "auto";                // as in Options
  std::string remainder = "telescope";       // as in Options
  std::vector<int> radix = {};               // as in Options (radixk methods only)
  std::string wire = "native";               // as in Options
  std::string rounding = "nearest";          // as in Options (format rgba8 only)
  // What is rendered of the volume and how it is coloured (ParaView's names in docs/options.md):
  std::vector<double> range = {};            // empty (the data's), or lo, hi: the values a normalized
                                             // transfer function or a ParaView preset spans
  std::vector<double> gradient_opacity = {}; // empty (off), or g0, a0, g1, a1, ...: opacity times a
                                             // piecewise-linear function of the gradient magnitude
  std::vector<double> clip_box = {};         // empty, or x0, x1, y0, y1, z0, z1: keep inside; in the data's
                                             // coordinates (origin + voxel * spacing, the bounds --stats reports)
  std::vector<double> clip_planes = {};      // nx, ny, nz, d per plane (keep where n.p <= d), up to six
  bool legend = false;                       // a colour bar with the range's values on the final image
};

// The settings' vocabulary: every row of options_table() (the compositing options) and then one
// per rendering field of RenderSettings that is one value (all but the size and the transfer
// function). Every front end reads its options from these rows.
std::span<const SettingInfo> settings_table();
// The row called `name`; throws Error for a name that is not one ("unknown setting 'x'").
const SettingInfo& setting_info(std::string_view name);
// The words a word setting takes (empty for any other), for the front ends' menus.
std::vector<std::string> setting_choices(std::string_view name);
// The value of setting `name` in `s` as text: words as they are, numbers in the shortest form
// that reads back equal, flags as true or false, lists comma-separated ("" for none).
std::string setting_text(const RenderSettings& s, std::string_view name);
// Sets setting `name` of `s` from `text` (the form setting_text writes; flags also take 1, 0,
// yes, no, on and off), after checking the value alone (its type, range or word). Throws Error
// naming the setting as `spelled` (default: its name), such as "--step must be in (0, 100]".
void set_setting(RenderSettings& s, std::string_view name, std::string_view text, std::string_view spelled = {});
// The compositing fields of `s`, and `s` with those of `o`.
Options options_of(const RenderSettings& s);
RenderSettings with_options(RenderSettings s, const Options& o);

// Where the eye is, as `sortlast render --azimuth --elevation --zoom --perspective`: azimuth 0,
// elevation 0 looks along -y with +z up; zoom 1 fits the volume.
struct View {
  double azimuth = 0, elevation = 0, zoom = 1;
  bool perspective = false;
  bool operator==(const View&) const = default;
};

// What the last frame measured: times are the largest over ranks, on the frame's root (also when
// kept distributed) and zero elsewhere; the rank_ fields are this rank's.
struct RenderStats {
  double t_frame = 0;      // the whole wait: render, composite and the result made ready, from a common start
  double t_render = 0;     // ray casting
  double t_composite = 0;  // the compositor's wall time
  std::int64_t samples = 0;       // over all ranks
  double rank_t_render = 0;
  bool rank_rendered = false;     // whether this rank's brick owns samples
  int ranks_compositing = 0;      // the ranks that took part in compositing (see skip_empty_ranks)
};

// A rendered frame: width x height premultiplied RGBA float pixels (row-major, row 0 at the top),
// of which those of `region` are the result; a view into the renderer, valid until its next call
// (render, update or a setter).
struct RenderedFrame {
  std::span<const float> pixels;
  Region region;
  std::int64_t width = 0, height = 0;
};

// The volume's values: the range of its finite voxels and their counts in equal bins over it.
struct ValueHistogram {
  double min = 0, max = 0;
  std::vector<std::int64_t> counts;
};

class Renderer {
 public:
  // Collective over `comm` (duplicated, so no message meets the caller's). Throws Error with the
  // same message on every rank for bricks that overlap, leave a hole, lie outside the volume or
  // admit no visibility order, a null pointer for a brick, or settings out of range.
  Renderer(MPI_Comm comm, const BrickSource& brick, RenderSettings settings = {});
  Renderer(MPI_Comm comm, const VolumeSource& volume, RenderSettings settings = {});
  ~Renderer();
  Renderer(Renderer&&) noexcept;
  Renderer& operator=(Renderer&&) noexcept;

  // Renders and composites one frame, collectively (every rank with the same view and target).
  // Throws Error for a zoom that is not positive, angles that are not finite or a root that is
  // not a rank.
  RenderedFrame render(const View& view = {}, Target target = {});
  // The caller's voxels changed (the same box, layout and type, at `voxels`, or where they were
  // when null): reads them again, exchanges the ghost voxels again. Collective.
  void update(const void* voxels = nullptr);
  // A volume read by the ranks: the next step of a time series, `volume` (a file with the
  // dimensions of the first, the same array), each rank reading only its brick, collectively.
  // A normalized transfer function keeps spanning the first step's range unless the range
  // setting fixes one. Throws Error, the same on every rank, for a file that fails on any, and
  // for a Renderer of the caller's bricks (which update() reads again).
  void set_volume(const std::string& volume);
  // Starts reading this rank's brick of `volume` on a thread of its own, for the set_volume()
  // to come (while frames render meanwhile), where the file allows it; not collective. A
  // set_volume() of another file waits for this read and drops it.
  void prefetch_volume(const std::string& volume);
  // A new transfer function (as RenderSettings::transfer / transfer_points), collectively.
  void set_transfer(const std::string& transfer);
  void set_transfer(std::span<const TransferPoint> points, bool shading = true);

  // The volume's finite voxels counted in `bins` (1..65536) equal bins over their range, every
  // voxel once (a reduction over the ranks' bricks); the same on every rank. Collective.
  ValueHistogram histogram(int bins = 256);

  // The settings of the frames to come, each collective (every rank passes the same, except for
  // threads) and cheap to repeat: calling one with the values in use changes nothing. On an
  // error every rank throws the same Error, naming the value (or the ranks that disagree), and
  // the renderer keeps the settings it had.
  //
  // The image size, each side 1..16384. The compositor's buffers are made again only when the
  // size changes; later frames of one size allocate no image.
  void set_size(std::int64_t width, std::int64_t height);
  // The compositing method (as RenderSettings::method; a radix given before must still fit it).
  void set_method(const std::string& method);
  // Every compositing option: the fields of Options.
  void set_options(const Options& options);
  // Every setting at once but the transfer function (see set_transfer), which is kept: those of
  // settings_table() and the size. `split` cannot change (it cut the bricks already).
  void set_settings(const RenderSettings& settings);
  // One setting of settings_table() by name, its value as text (as set_setting takes it).
  void set(std::string_view name, std::string_view text);
  // Ray-casting threads of this rank, 1..1024, or 0 for the rank's share of its node; the ranks
  // may pass different counts. The transfer tables are kept.
  void set_threads(int threads);
  // Takes this rank's part in a setter above that it cannot call (its arguments are unusable,
  // for `reason`): the other ranks' setter and this call throw the same Error. Collective.
  [[noreturn]] void refuse_settings(std::string_view reason);

  const RenderSettings& settings() const;  // as made and set since
  Options options() const;                 // the compositing fields of settings()
  int threads() const;                     // the ray-casting threads in use on this rank
  const RenderStats& stats() const;  // of the last frame
  int rank() const;
  int size() const;
  std::int64_t width() const;
  std::int64_t height() const;
  // The volume's bounds in its own coordinates, first voxel to last (origin + index * spacing):
  // x0, x1, y0, y1, z0, z1, as --stats reports them and the clip_box setting takes them; and its
  // voxel spacing. The same on every rank (of the first step, for a series).
  std::array<double, 6> bounds() const;
  std::array<double, 3> spacing() const;

  class Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

// Writes a frame's whole image (on its root, not kept distributed) as an 8-bit RGB PNG file, as
// `sortlast render` writes its frames: over black, each channel clamped to [0, 1]. The file is
// written whole or not at all (a temporary file renamed). Not collective. Throws Error naming
// the file for a frame without its whole image or a file that cannot be written.
void write_png(const std::string& path, const RenderedFrame& frame);
// The same for a whole width x height image of premultiplied RGBA floats (row 0 at the top),
// such as sl_render's `out` or a NumPy array of render()'s.
void write_png(const std::string& path, const float* rgba, std::int64_t width, std::int64_t height);

}  // namespace sortlast::api
