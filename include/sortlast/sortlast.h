/* sortlast's public C API (C99; also callable from Fortran through ISO_C_BINDING): sort-last
 * image compositing on the caller's MPI communicator, a thin layer over the C++ API of
 * sortlast.hpp. Every rank holds a full-size image of premultiplied pixels (colour channels
 * already multiplied by the opacity, opacity last); sl_composite composites them with "over" in
 * visibility order into one image on a root rank. No function lets a C++ exception escape. */
#ifndef SORTLAST_SORTLAST_H
#define SORTLAST_SORTLAST_H

#include <mpi.h>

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
 * "bslc", "radixk", "direct", "<schedule>-<encoding>", "serial"; NULL means "bsbrc") over a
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
 * means "ct-skin"), the compositing `method` (NULL: "bsbrc") and `threads` ray-casting threads per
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

/* The last frame's wall time in seconds on its root (0 elsewhere). */
double sl_renderer_frame_seconds(const sl_renderer* r);

/* The message of the last failed call on `r` ("" if none); valid until the next call on `r`. */
const char* sl_renderer_error(const sl_renderer* r);

/* Frees `r` (NULL is allowed). Collective over the communicator, before MPI_Finalize. */
void sl_renderer_destroy(sl_renderer* r);

#ifdef __cplusplus
}
#endif

#endif /* SORTLAST_SORTLAST_H */
