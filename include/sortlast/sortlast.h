/* sortlast's public C API (C99; also callable from Fortran through ISO_C_BINDING): sort-last
 * image compositing on the caller's MPI communicator, a thin layer over the C++ API of
 * sortlast.hpp. Every rank holds a full-size image of premultiplied pixels (colour channels
 * already multiplied by the opacity, opacity last); sl_composite composites them with "over" in
 * visibility order into one image on a root rank. No function lets a C++ exception escape. */
#ifndef SORTLAST_SORTLAST_H
#define SORTLAST_SORTLAST_H

#include <mpi.h>
#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct sl_compositor sl_compositor;

/* Pixel formats, channels interleaved per pixel: RGBA as float, grey + opacity as double, grey +
 * opacity as float, RGBA as uint8_t (0..255); and RGBA + depth as float, composited by depth
 * (nearest non-blank fragment wins, ties to the earlier rank of the order; blank: opacity 0 or
 * depth +inf; blank result pixels read 0, 0, 0, 0, +inf). */
typedef enum { SL_RGBA32, SL_GA64, SL_GA32, SL_RGBA8, SL_RGBAZ32 } sl_format;

/* Makes a compositor of width x height images of `format` with `method` ("bsbrc", "bs", "bsbr",
 * "bslc", "radixk", "direct", "<schedule>-<encoding>", "serial"; NULL means the default, "radixk-auto") over a
 * duplicate of `comm`. Collective over `comm`, after MPI_Init. Returns NULL on error, on every
 * rank alike (also when the ranks' arguments differ), having printed the message on stderr. */
sl_compositor* sl_compositor_create(MPI_Comm comm, int width, int height, sl_format format, const char* method);

/* Composites one frame, collectively. `pixels`: this rank's width x height pixels, row-major,
 * only read. `order`: the communicator's ranks front to back (order[0] nearest the viewer), or
 * NULL for rank order. `out`: room for width x height pixels, written on rank `root` only (may be
 * NULL elsewhere). Returns 0 on success, non-zero on error with the message in sl_error: on every
 * rank alike, before anything is sent, when any rank's arguments are bad or differ from the
 * others' (root, order); `c` stays usable. */
int sl_composite(sl_compositor* c, const void* pixels, const int* order, int root, void* out);

/* How a compositor composites, beyond its method: made with the defaults (method "radixk-auto", no
 * background, remainder "telescope", radix chosen by the library, wire "native"), changed by the
 * setters, read by sl_compositor_create_with. Opaque, so that a new option is a new setter and no
 * caller's struct changes size. Not collective. NULL from create means out of memory. */
typedef struct sl_options sl_options;
sl_options* sl_options_create(void);
void sl_options_destroy(sl_options* options);

/* Each sets one option (the meaning of each is that of sortlast::api::Options in sortlast.hpp).
 * The values are checked by sl_compositor_create_with, on every rank alike. A setter given NULL
 * where a value is needed, or a negative count, returns non-zero and makes the compositor that
 * these options create fail with that message; otherwise it returns 0. */
int sl_options_set_method(sl_options* options, const char* method);
/* `count` premultiplied values, one per channel (0..1); count 0: no background. */
int sl_options_set_background(sl_options* options, const double* values, int count);
/* "telescope" or "fold": how binary-swap runs on a process count that is not a power of two. */
int sl_options_set_remainder(sl_options* options, const char* remainder);
/* radixk-*: the k of each of `rounds` rounds, their product the number of ranks; 0: default. */
int sl_options_set_radix(sl_options* options, const int* radix, int rounds);
/* "native", "half" or "rgba8": how pixels travel between ranks (compositing is unchanged). */
int sl_options_set_wire(sl_options* options, const char* wire);
/* "nearest" or "down": how "over" rounds rgba8 pixels (sortlast::api::Options::rounding). */
int sl_options_set_rounding(sl_options* options, const char* rounding);

/* Any option by the name of its row in sortlast::api::options_table() ("method", "parts",
 * "remainder", "radix", "wire", "rounding", "background"; docs/options.md lists them), its value
 * as text: a word, a number, true or false, or a comma-separated list ("4,2"). The value is
 * checked at once: a bad one returns non-zero and makes the compositor fail with its message. */
int sl_options_set(sl_options* options, const char* name, const char* value);

/* sl_compositor_create with all of `options` (NULL: the defaults); the same contract. */
sl_compositor* sl_compositor_create_with(MPI_Comm comm, int width, int height, sl_format format,
                                         const sl_options* options);

/* The pixels a rank holds after a frame kept distributed: those of [x0, x1) x [y0, y1) whose
 * index y * width + x (whose row y, when `rows` is 1) is congruent to `phase` modulo `stride`
 * (stride 1 except for the interleaved methods: bsi-* over pixels, bslc and bsir-* over rows). */
typedef struct {
  int64_t x0, y0, x1, y1, phase, stride, rows;
} sl_region;

/* Composites one frame collectively, as sl_composite, but leaves each rank its own piece of the
 * result instead of gathering it: `*piece` is set to width x height pixels owned by `c`, valid
 * until the next call on `c`, of which those of `*region` are this rank's part of the final image
 * (an empty region on a rank that holds none). Returns 0, or non-zero as sl_composite does. */
int sl_composite_distributed(sl_compositor* c, const void* pixels, const int* order, const void** piece,
                             sl_region* region);

/* What the last frame measured (see sortlast::api::Stats): the totals over ranks are known on the
 * frame's root (rank 0 for sl_composite_distributed) and zero elsewhere; rank_* are this rank's. */
typedef struct {
  double t_comp, t_comm, t_total, t_gather, t_frame;
  int64_t m_max, bytes_sent;
  int stages;
  int64_t rank_bytes_sent, rank_bytes_received;
  double rank_t_comp, rank_t_comm;
  double rank_t_encode, rank_t_composite, rank_t_gather, rank_t_frame;
} sl_stats;

/* Writes the last frame's statistics of `c` to `stats`, of which the caller passes the size
 * (sizeof(sl_stats)), so that later fields added at the end never reach past an older caller's
 * struct. Returns 0, or non-zero for a NULL argument. */
int sl_get_stats(const sl_compositor* c, sl_stats* stats, size_t stats_size);

/* The message of the last failed call on `c` ("" if none); valid until the next call on `c`. */
const char* sl_error(const sl_compositor* c);

/* Frees `c` (NULL is allowed). Collective over the communicator, before MPI_Finalize. */
void sl_compositor_destroy(sl_compositor* c);

/* --- Rendering the caller's own bricks (the C face of sortlast/render.hpp) --------------------- */

typedef struct sl_renderer sl_renderer;

/* The voxel types of a brick. */
typedef enum { SL_UINT8, SL_INT8, SL_UINT16, SL_INT16, SL_FLOAT32 } sl_voxel_type;

/* This rank's brick of the caller's decomposition: `voxels` holds the voxels of the box
 * [lo, hi) (global voxel indices, x y z) grown by `ghost` layers on every side and clipped to the
 * volume, x fastest; read at sl_renderer_create and sl_renderer_update only. A rank holding
 * nothing gives lo == hi (and may give NULL). `spacing` all 0 means 1, 1, 1. */
typedef struct {
  const void* voxels;
  sl_voxel_type type;
  long long lo[3], hi[3];
  long long global_dims[3];
  double spacing[3];
  int ghost;
} sl_brick;

/* Makes a renderer of width x height images of the bricks over a duplicate of `comm`, with the
 * transfer function `transfer` (a preset: "ct-skin", "ct-bone", "mri", "cube", or JSON text; NULL
 * means "ct-skin"), the compositing `method` (NULL: the default, "radixk-auto") and `threads` ray-casting threads per
 * rank (0: the rank's share of its node). Collective, after MPI_Init. Returns NULL on every rank
 * on error (bricks that overlap, leave a hole or lie outside the volume, a NULL brick or voxels),
 * having printed the same message on stderr on every rank. */
sl_renderer* sl_renderer_create(MPI_Comm comm, const sl_brick* brick, int width, int height, const char* transfer,
                                const char* method, int threads);

/* Renders one frame collectively: the eye `azimuth` degrees about z and `elevation` above the
 * xy plane (0, 0 looks along -y with +z up), `zoom` 1 fitting the volume, `perspective` 0 or 1.
 * `out`: room for width x height x 4 floats (premultiplied RGBA, row 0 at the top), written on
 * rank `root` only (may be NULL elsewhere). Returns 0, or non-zero with the message in
 * sl_renderer_error (the same on every rank). */
int sl_render(sl_renderer* r, double azimuth, double elevation, double zoom, int perspective, int root, float* out);

/* The caller's voxels changed: reads them again at `voxels` (NULL: where they were), exchanging
 * the ghost voxels again. Collective; returns 0 or non-zero as sl_render. */
int sl_renderer_update(sl_renderer* r, const void* voxels);

/* The settings of the frames to come, each collective and cheap to repeat (the values in use
 * change nothing). Each returns 0, or non-zero with the message in sl_renderer_error, the same on
 * every rank, the renderer keeping the settings it had: for a value out of range or unknown, or
 * ranks that pass different sizes or options. */
/* The image size, each side 1..16384; the buffers are made again only when it changes. */
int sl_renderer_set_size(sl_renderer* r, int width, int height);
/* The compositing method, as for sl_renderer_create (NULL is refused). */
int sl_renderer_set_method(sl_renderer* r, const char* method);
/* Every compositing option (see sl_options; NULL: the defaults). A background is composited
 * behind the frame (4 premultiplied values). A setter's refusal recorded in `options` is this
 * call's error. */
int sl_renderer_set_options(sl_renderer* r, const sl_options* options);
/* Ray-casting threads of this rank (1..1024; 0: its share of the node); ranks may differ. */
int sl_renderer_set_threads(sl_renderer* r, int threads);
/* Any setting by the name of its row in sortlast::api::settings_table() (the compositing options
 * above, then "format", "skip_empty_ranks", "step", "termination", "renderer", "compact_memory",
 * "threads", "shading"; docs/options.md), its value as text, as sl_options_set takes it. */
int sl_renderer_set(sl_renderer* r, const char* name, const char* value);
/* The value of setting `name` as text into `out` (room for `size` bytes, zero-terminated);
 * returns the text's length, or -1 (with the message in sl_renderer_error) for an unknown name,
 * a NULL argument or too little room. Not collective. */
int sl_renderer_get(sl_renderer* r, const char* name, char* out, size_t size);
/* A new transfer function: a preset or JSON text, as for sl_renderer_create (NULL: "ct-skin"). */
int sl_renderer_set_transfer(sl_renderer* r, const char* transfer);
/* The image size in use; returns 0, or non-zero for a NULL argument. Not collective. */
int sl_renderer_get_size(const sl_renderer* r, int* width, int* height);
/* The ray-casting threads in use on this rank (0 for NULL). Not collective. */
int sl_renderer_get_threads(const sl_renderer* r);

/* The last frame's wall time in seconds on its root (0 elsewhere). */
double sl_renderer_frame_seconds(const sl_renderer* r);

/* Writes `rgba` (a frame of the renderer's size in use, as sl_render wrote it to `out`) as an
 * 8-bit RGB PNG file, as `sortlast render` does: over black, whole or not at all. Returns 0, or
 * non-zero with the message in sl_renderer_error (a NULL argument, a file that cannot be
 * written). Not collective. */
int sl_renderer_write_png(sl_renderer* r, const char* path, const float* rgba);

/* The message of the last failed call on `r` ("" if none); valid until the next call on `r`. */
const char* sl_renderer_error(const sl_renderer* r);

/* Frees `r` (NULL is allowed). Collective over the communicator, before MPI_Finalize. */
void sl_renderer_destroy(sl_renderer* r);

#ifdef __cplusplus
}
#endif

#endif /* SORTLAST_SORTLAST_H */
