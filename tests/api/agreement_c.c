/* The C API when the ranks' calls do not agree, or one rank's input is bad: every case must fail on
 * every rank with the same message naming the field or the rank at fault (checked on every rank;
 * sl_compositor_create's message is read back from stderr), and nothing may hang (ctest's timeout).
 * After a refused frame the compositor must composite correctly again. Exits non-zero on every
 * rank if any rank saw a case go wrong. Build as C99 with POSIX. */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <sortlast/sortlast.h>

enum { W = 24, H = 16 };

static int rank = 0, ranks = 0, failures = 0;

static void fail(const char* what, const char* got) {
  fprintf(stderr, "rank %d: FAILED %s; got: \"%s\"\n", rank, what, got);
  ++failures;
}

/* "rank 3", "ranks 1 and 2", "ranks 1-4": the ranks from..to as the messages list them. */
static const char* rank_list(int from, int to) {
  static char lists[4][64];
  static int next = 0;
  char* text = lists[next++ % 4];
  if (from == to) snprintf(text, 64, "rank %d", from);
  else if (to == from + 1) snprintf(text, 64, "ranks %d and %d", from, to);
  else snprintf(text, 64, "ranks %d-%d", from, to);
  return text;
}

/* The message must contain each of `parts` (NULL-terminated). */
static void expect_parts(const char* what, const char* message, const char* const* parts) {
  if (rank == 0) printf("%s: %s%s", what, message, strchr(message, '\n') ? "" : "\n");
  for (; *parts != NULL; ++parts)
    if (strstr(message, *parts) == NULL) {
      char line[512];
      snprintf(line, sizeof line, "%s: the message lacks \"%s\"", what, *parts);
      fail(line, message);
      return;
    }
}

/* Makes a compositor that must be refused on every rank; returns what it printed on stderr. */
static const char* refused_create(const char* what, int width, int height, sl_format format, const char* method) {
  static char text[4096];
  fflush(stderr);
  FILE* capture = tmpfile();
  const int saved = dup(2);
  dup2(fileno(capture), 2);
  sl_compositor* c = sl_compositor_create(MPI_COMM_WORLD, width, height, format, method);
  fflush(stderr);
  dup2(saved, 2);
  close(saved);
  rewind(capture);
  const size_t n = fread(text, 1, sizeof text - 1, capture);
  text[n] = '\0';
  fclose(capture);
  if (c != NULL) {
    fail(what, "a compositor (expected NULL)");
    sl_compositor_destroy(c);
  }
  return text;
}

/* This rank's premultiplied pixels: a uniform half-transparent colour. */
static void draw(float* pixels) {
  for (int i = 0; i < W * H; ++i) {
    pixels[4 * i + 0] = 0.5f * (float)(rank % 2);
    pixels[4 * i + 1] = 0.25f;
    pixels[4 * i + 2] = 0.0f;
    pixels[4 * i + 3] = 0.5f;
  }
}

/* A frame that every rank calls alike: it must succeed, with the opacity of P layers of 0.5. */
static void good_frame(sl_compositor* c, const float* mine, float* out, const char* after) {
  if (sl_composite(c, mine, NULL, 0, out) != 0) {
    char line[256];
    snprintf(line, sizeof line, "a good frame after %s", after);
    fail(line, sl_error(c));
    return;
  }
  float want = 1.0f;
  for (int k = 0; k < ranks; ++k) want *= 0.5f;
  want = 1.0f - want;
  if (rank == 0 && (out[3] < want - 1e-6f || out[3] > want + 1e-6f)) fail("the good frame's opacity", "a wrong value");
}

/* A frame that must be refused on every rank with a message holding `parts`. */
static void refused_frame(sl_compositor* c, const char* what, const float* pixels, const int* order, int root,
                          float* out, const char* const* parts) {
  if (sl_composite(c, pixels, order, root, out) == 0) {
    fail(what, "success (expected an error)");
    return;
  }
  expect_parts(what, sl_error(c), parts);
}

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  const int last = ranks - 1;
  char a[256], b[256];

  float* mine = malloc(sizeof(float) * 4 * W * H);
  float* out = malloc(sizeof(float) * 4 * W * H);
  int* order = malloc(sizeof(int) * (size_t)ranks);
  draw(mine);
  sl_compositor* c = sl_compositor_create(MPI_COMM_WORLD, W, H, SL_RGBA32, "bsbrc");
  if (c == NULL) fail("making the compositor", "NULL");

  if (c != NULL) {
    good_frame(c, mine, out, "nothing");

    /* NULL pixels on the last rank only. */
    snprintf(a, sizeof a, "rank %d: the pixels to composite are a null pointer", last);
    const char* null_pixels[] = {a, NULL};
    refused_frame(c, "NULL pixels on one rank", rank == last ? NULL : mine, NULL, 0, out, null_pixels);
    if (strcmp(sl_error(c), a) != 0) fail("NULL pixels: the exact message", sl_error(c));
    good_frame(c, mine, out, "NULL pixels");

    /* A bad order on the last rank only (its first rank twice). */
    for (int k = 0; k < ranks; ++k) order[k] = k;
    order[1] = 0;
    snprintf(a, sizeof a, "rank %d: visibility order is not a permutation of the ranks (at entry 1: 0)", last);
    snprintf(b, sizeof b, "ranks disagree on the visibility order: rank %d differs from %s", last, rank_list(0, last - 1));
    const char* bad_order[] = {a, b, NULL};
    refused_frame(c, "a bad order on one rank", mine, rank == last ? order : NULL, 0, out, bad_order);
    good_frame(c, mine, out, "a bad order");

    /* Different roots: 0 on rank 0, 1 on the others. */
    snprintf(a, sizeof a, "ranks disagree on the root: 0 on rank 0, 1 on %s", rank_list(1, last));
    const char* roots[] = {a, NULL};
    refused_frame(c, "different roots", mine, NULL, rank == 0 ? 0 : 1, out, roots);
    if (strcmp(sl_error(c), a) != 0) fail("different roots: the exact message", sl_error(c));
    good_frame(c, mine, out, "different roots");

    /* Different (valid) orders: back to front on rank 0, rank order elsewhere. */
    for (int k = 0; k < ranks; ++k) order[k] = ranks - 1 - k;
    snprintf(a, sizeof a, "ranks disagree on the visibility order: %s %s from rank 0", rank_list(1, last),
             ranks == 2 ? "differs" : "differ");
    const char* orders[] = {a, NULL};
    refused_frame(c, "different orders", mine, rank == 0 ? order : NULL, 0, out, orders);
    if (strcmp(sl_error(c), a) != 0) fail("different orders: the exact message", sl_error(c));
    good_frame(c, mine, out, "different orders");

    /* A root that is no rank, on every rank alike. */
    snprintf(a, sizeof a, "root %d is not a rank of %d", ranks, ranks);
    const char* bad_root[] = {a, NULL};
    refused_frame(c, "a root that is not a rank", mine, NULL, ranks, out, bad_root);
    if (strcmp(sl_error(c), a) != 0) fail("a bad root: the exact message", sl_error(c));
    good_frame(c, mine, out, "a bad root");

    /* NULL out on the root only (rank 1). */
    const char* null_out_text = "rank 1: the output `out` of root rank 1 is a null pointer";
    const char* null_out[] = {null_out_text, NULL};
    refused_frame(c, "NULL out on the root", mine, NULL, 1, rank == 1 ? NULL : out, null_out);
    if (strcmp(sl_error(c), null_out_text) != 0) fail("NULL out: the exact message", sl_error(c));
    good_frame(c, mine, out, "NULL out on the root");
  }
  sl_compositor_destroy(c);

  /* Creation: different widths, formats, methods; a bad format on one rank; sizes too large. */
  snprintf(a, sizeof a, "sortlast: error: ranks disagree on the image width: 24 on rank 0, 25 on %s\n",
           rank_list(1, last));
  const char* widths[] = {a, NULL};
  expect_parts("different widths", refused_create("different widths", rank == 0 ? 24 : 25, H, SL_RGBA32, NULL), widths);

  snprintf(a, sizeof a, "ranks disagree on the pixel format: rgba8 on rank 0, rgba32 on %s\n", rank_list(1, last));
  const char* formats[] = {a, NULL};
  expect_parts("different formats",
               refused_create("different formats", W, H, rank == 0 ? SL_RGBA8 : SL_RGBA32, NULL), formats);

  snprintf(a, sizeof a, "ranks disagree on the method and options: %s %s from rank 0\n", rank_list(1, last),
           ranks == 2 ? "differs" : "differ");
  const char* methods[] = {a, NULL};
  expect_parts("different methods", refused_create("different methods", W, H, SL_RGBA32, rank == 0 ? "bs" : NULL),
               methods);

  snprintf(a, sizeof a, "sortlast: error: rank %d: unknown sl_format 99\n", last);
  const char* bad_format[] = {a, NULL};
  expect_parts("a bad sl_format on one rank",
               refused_create("a bad sl_format", W, H, rank == last ? (sl_format)99 : SL_RGBA32, NULL), bad_format);

  const char* overflow[] = {"image of 1073741824 x 1073741824 rgba32 pixels needs ",
                            " GiB, more than 64-bit sizes can address", NULL};
  expect_parts("an overflowing size", refused_create("an overflowing size", 1 << 30, 1 << 30, SL_RGBA32, NULL),
               overflow);

  const char* memory[] = {"image of 2097152 x 2097152 rgba32 pixels needs 6.55e+04 GiB, more than the ",
                          " GiB of memory of this machine", NULL};
  expect_parts("a size beyond memory", refused_create("a size beyond memory", 1 << 21, 1 << 21, SL_RGBA32, NULL),
               memory);

  snprintf(a, sizeof a, "rank %d: image of 1073741824 x 1073741824 rgba32 pixels needs ", last);
  const char* one_huge[] = {a, "ranks disagree on the image width: ", NULL};
  expect_parts("an overflowing size on one rank",
               refused_create("an overflowing size on one rank", rank == last ? 1 << 30 : W,
                              rank == last ? 1 << 30 : H, SL_RGBA32, NULL),
               one_huge);

  free(mine);
  free(out);
  free(order);
  int any = 0;
  MPI_Allreduce(&failures, &any, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
  if (rank == 0) printf("C agreement cases on %d ranks: %s\n", ranks, any ? "FAILED" : "all refused alike");
  MPI_Finalize();
  return any ? 1 : 0;
}
