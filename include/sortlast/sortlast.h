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

#ifdef __cplusplus
}
#endif

#endif /* SORTLAST_SORTLAST_H */
