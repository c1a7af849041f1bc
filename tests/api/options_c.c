/* The C API's options and statistics at P ranks: sl_options' radix, remainder and wire give the
 * default's image (within the wire's rounding) with the stages and bytes they imply; pieces of
 * sl_composite_distributed put together are the gathered image; sl_get_stats fills only the size
 * it is given; bad values make sl_compositor_create_with return NULL on every rank. Exits non-zero
 * on every rank if any rank saw a case go wrong. Build as C99. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <sortlast/sortlast.h>

enum { WIDTH = 29, HEIGHT = 19, PIXELS = WIDTH * HEIGHT };

static int rank, ranks, failures;

static void fail(const char* what) {
  fprintf(stderr, "rank %d: FAILED %s\n", rank, what);
  ++failures;
}

/* This rank's premultiplied RGBA image: a half-transparent band that moves with the rank. */
static void draw(float* pixels) {
  for (int i = 0; i < PIXELS; ++i) {
    const int x = i % WIDTH, y = i / WIDTH, inside = x >= 2 * rank && x < 2 * rank + 15 && y > rank;
    const float a = inside ? 0.3f + 0.1f * (float)(rank % 4) : 0.0f;
    pixels[4 * i] = a * (float)x / WIDTH;
    pixels[4 * i + 1] = a * (float)y / HEIGHT;
    pixels[4 * i + 2] = a * 0.5f;
    pixels[4 * i + 3] = a;
  }
}

static double difference(const float* a, const float* b) {
  double most = 0;
  for (int i = 0; i < 4 * PIXELS; ++i) most = fmax(most, fabs((double)a[i] - (double)b[i]));
  return most;
}

static int largest(int value) {
  int most = 0;
  MPI_Allreduce(&value, &most, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
  return most;
}

/* Composites this rank's image with `o` into `out` (rank 0) and `stats`; 0 on success. */
static int composite(const sl_options* o, float* out, sl_stats* stats) {
  static float mine[4 * PIXELS];
  draw(mine);
  sl_compositor* c = sl_compositor_create_with(MPI_COMM_WORLD, WIDTH, HEIGHT, SL_RGBA32, o);
  if (c == NULL) return 1;
  int rc = sl_composite(c, mine, NULL, 0, out);
  if (rc != 0) fprintf(stderr, "rank %d: %s\n", rank, sl_error(c));
  if (sl_get_stats(c, stats, sizeof *stats) != 0) rc = 1;
  sl_compositor_destroy(c);
  return rc;
}

/* `o` must give `reference` within `tolerance` with `stages` stages at most (0: not checked);
 * returns the bytes sent (on rank 0). */
static long long same_image(const char* what, const sl_options* o, const float* reference, double tolerance,
                            int stages) {
  static float out[4 * PIXELS];
  sl_stats s;
  if (composite(o, out, &s) != 0) {
    fail(what);
    return 0;
  }
  char line[200];
  if (rank == 0 && difference(out, reference) > tolerance) {
    snprintf(line, sizeof line, "%s: differs from the default by %g", what, difference(out, reference));
    fail(line);
  }
  const int most = largest(s.stages);
  if (stages > 0 && most != stages) {
    snprintf(line, sizeof line, "%s: %d stages, not %d", what, most, stages);
    fail(line);
  }
  if (rank == 0 && !(s.t_frame > 0 && s.t_total > 0 && s.bytes_sent > 0)) {
    snprintf(line, sizeof line, "%s: t_frame %g, t_total %g, bytes_sent %lld", what, s.t_frame, s.t_total,
             (long long)s.bytes_sent);
    fail(line);
  }
  if (rank == 0) printf("%-22s stages %d  bytes sent %lld\n", what, most, (long long)s.bytes_sent);
  return (long long)s.bytes_sent;
}

static void options_change_what_they_should(void) {
  static float reference[4 * PIXELS];
  sl_stats s;
  if (composite(NULL, reference, &s) != 0) fail("the default compositor");
  sl_options* o = sl_options_create();
  sl_options_set_method(o, "radixk-rle");
  const int one_round[1] = {ranks};
  sl_options_set_radix(o, one_round, 1);
  same_image("radix {P}", o, reference, 1e-6, 1);
  sl_options_destroy(o);

  o = sl_options_create();
  sl_options_set_method(o, "bsbrc");
  sl_options_set_remainder(o, "fold");
  same_image("bsbrc remainder fold", o, reference, 1e-6, 0);
  sl_options_set_method(o, "bs");
  sl_options_set_remainder(o, "telescope");
  const long long native = same_image("bs wire native", o, reference, 1e-6, 0);
  sl_options_set_wire(o, "half");
  const long long half = same_image("bs wire half", o, reference, 4e-3 * ranks, 0);
  sl_options_set_wire(o, "rgba8");
  const long long narrow = same_image("bs wire rgba8", o, reference, 4.0 / 255 * ranks, 0);
  if (rank == 0 && !(narrow < half && half < native)) fail("the narrower wires send fewer bytes");
  sl_options_destroy(o);
}

/* Every rank's piece of a frame kept distributed, summed on rank 0, must be the gathered image,
 * each pixel in exactly one piece. */
static void pieces_make_the_image(const char* method) {
  static float mine[4 * PIXELS], gathered[4 * PIXELS], piece[4 * PIXELS], whole[4 * PIXELS];
  static int owned[PIXELS], cover[PIXELS];
  char line[200];
  sl_options* o = sl_options_create();
  sl_options_set_method(o, method);
  sl_stats s;
  if (composite(o, gathered, &s) != 0) fail(method);
  draw(mine);
  sl_compositor* c = sl_compositor_create_with(MPI_COMM_WORLD, WIDTH, HEIGHT, SL_RGBA32, o);
  sl_options_destroy(o);
  const void* result = NULL;
  sl_region g;
  if (c == NULL || sl_composite_distributed(c, mine, NULL, &result, &g) != 0) {
    snprintf(line, sizeof line, "%s kept distributed: %s", method, c ? sl_error(c) : "no compositor");
    fail(line);
    sl_compositor_destroy(c);
    return;
  }
  memset(piece, 0, sizeof piece);
  memset(owned, 0, sizeof owned);
  for (int64_t y = g.y0; y < g.y1; ++y)
    for (int64_t x = g.x0; x < g.x1; ++x) {
      const int64_t i = y * WIDTH + x;
      if (((g.rows ? y : i) - g.phase) % g.stride != 0) continue;
      owned[i] = 1;
      memcpy(&piece[4 * i], (const float*)result + 4 * i, 4 * sizeof(float));
    }
  MPI_Reduce(piece, whole, 4 * PIXELS, MPI_FLOAT, MPI_SUM, 0, MPI_COMM_WORLD);
  MPI_Reduce(owned, cover, PIXELS, MPI_INT, MPI_SUM, 0, MPI_COMM_WORLD);
  if (sl_get_stats(c, &s, sizeof s) != 0 || (rank == 0 && !(s.t_frame > 0))) fail("stats of a frame kept distributed");
  sl_compositor_destroy(c);
  if (rank != 0) return;
  for (int i = 0; i < PIXELS; ++i)
    if (cover[i] != 1) {
      snprintf(line, sizeof line, "%s kept distributed: pixel %d is in %d pieces", method, i, cover[i]);
      fail(line);
      return;
    }
  if (difference(whole, gathered) != 0) {
    snprintf(line, sizeof line, "%s kept distributed: the pieces differ from the gathered image", method);
    fail(line);
  }
}

/* `o` must make sl_compositor_create_with fail on every rank (its message is on stderr). */
static void refused(const char* what, const sl_options* o) {
  sl_compositor* c = sl_compositor_create_with(MPI_COMM_WORLD, WIDTH, HEIGHT, SL_RGBA32, o);
  const int made = c != NULL;
  sl_compositor_destroy(c);
  if (largest(made) != 0) fail(what);
}

static void bad_values_refused(void) {
  sl_options* o = sl_options_create();
  sl_options_set_remainder(o, "zigzag");
  refused("an unknown remainder", o);
  sl_options_destroy(o);

  o = sl_options_create();
  sl_options_set_wire(o, rank == ranks - 1 ? "float8" : "native");
  refused("an unknown wire format on the last rank", o);
  sl_options_destroy(o);

  o = sl_options_create();
  sl_options_set_rounding(o, "down"); /* for rgba8 pixels only; these are rgba32 */
  refused("rounding down of float pixels", o);
  sl_options_destroy(o);

  o = sl_options_create();
  const int too_many[1] = {ranks + 1};
  sl_options_set_method(o, "radixk");
  sl_options_set_radix(o, too_many, 1);
  refused("a radix whose product is not P", o);
  sl_options_destroy(o);

  o = sl_options_create();
  if ((sl_options_set_radix(o, NULL, rank == 0 ? 2 : 0) != 0) != (rank == 0)) fail("NULL radix values refused");
  refused("NULL radix values on rank 0", o);
  sl_options_destroy(o);

  o = sl_options_create();
  if (sl_options_set(o, "wire", "float8") == 0) fail("sl_options_set checks the value at once");
  refused("a wire format sl_options_set refused", o);
  sl_options_destroy(o);

  o = sl_options_create();
  if (sl_options_set(o, "method", "bs") != 0 || sl_options_set(o, "remainder", "fold") != 0 ||
      sl_options_set(o, "radix", "") != 0 || sl_options_set(o, "background", "0,0,0,1") != 0)
    fail("sl_options_set takes every row's text");
  sl_compositor* named = sl_compositor_create_with(MPI_COMM_WORLD, WIDTH, HEIGHT, SL_RGBA32, o);
  if (named == NULL) fail("options set by name make a compositor");
  sl_compositor_destroy(named);
  sl_options_destroy(o);

  o = sl_options_create();
  if (sl_options_set_wire(o, NULL) == 0 || sl_options_set_radix(o, too_many, -1) == 0) fail("NULL or negative refused");
  refused("a NULL wire format", o);
  sl_options_destroy(o);

  /* A caller's struct older than sl_stats: only its size is written. */
  sl_compositor* c = sl_compositor_create(MPI_COMM_WORLD, WIDTH, HEIGHT, SL_RGBA32, NULL);
  static float mine[4 * PIXELS], out[4 * PIXELS];
  draw(mine);
  sl_stats s;
  memset(&s, 0xff, sizeof s);
  if (c == NULL || sl_composite(c, mine, NULL, 0, out) != 0 || sl_get_stats(c, &s, sizeof(double)) != 0 ||
      (rank == 0 && !(s.t_comp >= 0)) || s.t_comm == s.t_comm /* still the NaN bytes written above */)
    fail("sl_get_stats writes only the size it is given");
  if (sl_get_stats(c, NULL, sizeof s) == 0 || sl_get_stats(NULL, &s, sizeof s) == 0) fail("sl_get_stats refuses NULL");
  sl_compositor_destroy(c);
}

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  options_change_what_they_should();
  const char* methods[] = {"bsbrc", "bslc", "bsi-rle", "radixk", "direct-brc"};
  for (size_t k = 0; k < sizeof methods / sizeof methods[0]; ++k) pieces_make_the_image(methods[k]);
  bad_values_refused();
  int any = 0;
  MPI_Allreduce(&failures, &any, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
  if (rank == 0) printf("C options on %d ranks: %s\n", ranks, any ? "FAILED" : "all as expected");
  MPI_Finalize();
  return any ? 1 : 0;
}
