/* sortlast's C API on a split communicator: the ranks split into two halves, each half composites
 * its own image twice with one compositor (a shuffled order to its first rank, then rank order to
 * its last rank), and the root checks the result against "over" computed here front to back.
 * Exits non-zero on every rank of a half whose result is wrong. Build as C99. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include <sortlast/sortlast.h>

enum { WIDTH = 37, HEIGHT = 23 };

/* The premultiplied RGBA pixel (x, y) that rank `r` of half `half` draws: a band of columns,
 * blank on every third diagonal, half transparent and coloured by the rank. */
static void draw(int r, int half, int x, int y, float* rgba) {
  const int inside = x >= 3 * r && x < 3 * r + 20 && (x + 2 * y + r) % 3 != 0;
  const float a = inside ? 0.25f + 0.125f * (float)(r % 4) : 0.0f;
  rgba[0] = a * (float)(r + 1) / 8.0f;
  rgba[1] = a * (float)(half + 1) / 4.0f;
  rgba[2] = a * (float)((x + y) % 5) / 4.0f;
  rgba[3] = a;
}

/* The image of the ranks of `order` (front first) composited with "over", into `out`. */
static void expected(int ranks, const int* order, int half, float* out) {
  for (int y = 0; y < HEIGHT; ++y)
    for (int x = 0; x < WIDTH; ++x) {
      float* acc = out + 4 * (y * WIDTH + x);
      acc[0] = acc[1] = acc[2] = acc[3] = 0.0f;
      for (int k = 0; k < ranks; ++k) {
        float p[4];
        draw(order[k], half, x, y, p);
        const float transmit = 1.0f - acc[3];
        for (int c = 0; c < 4; ++c) acc[c] += transmit * p[c];
      }
    }
}

/* The RGBA + depth pixel (x, y) of rank `r` for depth compositing: opaque, at a depth that ties
 * with other ranks' now and then, or the background (+inf) on every fourth column of the rank. */
static void draw_depth(int r, int x, int y, float* p) {
  const int blank = (x + r) % 4 == 0;
  p[0] = (float)(r + 1) / 8.0f;
  p[1] = (float)(x % 3) / 2.0f;
  p[2] = (float)(y % 5) / 4.0f;
  p[3] = blank ? 0.0f : 1.0f;
  p[4] = blank ? INFINITY : (float)((x * 7 + y * 3 + r * 5) % 6);
}

/* Whether `out` holds, at every pixel, the nearest non-blank fragment of the ranks (ties to the
 * lowest rank), and (0, 0, 0, 0, +inf) where no rank has one. */
static int depth_correct(int ranks, const float* out) {
  for (int y = 0; y < HEIGHT; ++y)
    for (int x = 0; x < WIDTH; ++x) {
      float best[5] = {0.0f, 0.0f, 0.0f, 0.0f, INFINITY};
      for (int r = 0; r < ranks; ++r) {
        float p[5];
        draw_depth(r, x, y, p);
        if (p[3] > 0.0f && p[4] < best[4])
          for (int c = 0; c < 5; ++c) best[c] = p[c];
      }
      for (int c = 0; c < 5; ++c)
        if (out[5 * (y * WIDTH + x) + c] != best[c]) return 0;
    }
  return 1;
}

/* The largest difference between two images. */
static float max_difference(const float* a, const float* b) {
  float worst = 0.0f;
  for (int i = 0; i < 4 * WIDTH * HEIGHT; ++i) worst = fmaxf(worst, fabsf(a[i] - b[i]));
  return worst;
}

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int world_rank = 0, world_size = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &world_rank);
  MPI_Comm_size(MPI_COMM_WORLD, &world_size);
  const int half = world_rank < world_size / 2 ? 0 : 1;
  MPI_Comm comm;
  MPI_Comm_split(MPI_COMM_WORLD, half, world_rank, &comm);
  int rank = 0, ranks = 0;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &ranks);

  float* mine = malloc(sizeof(float) * 4 * WIDTH * HEIGHT);
  float* out = malloc(sizeof(float) * 4 * WIDTH * HEIGHT);
  float* want = malloc(sizeof(float) * 4 * WIDTH * HEIGHT);
  int* order = malloc(sizeof(int) * (size_t)ranks);
  int* rank_order = malloc(sizeof(int) * (size_t)ranks);
  for (int y = 0; y < HEIGHT; ++y)
    for (int x = 0; x < WIDTH; ++x) draw(rank, half, x, y, mine + 4 * (y * WIDTH + x));
  for (int k = 0; k < ranks; ++k) {
    order[k] = ranks - 1 - k; /* back to front, then the first two swapped: 1, 0 or P-2, P-1, P-3, ..., 0 */
    rank_order[k] = k;
  }
  if (ranks >= 3) {
    order[0] = ranks - 2;
    order[1] = ranks - 1;
  }

  int failed = 0;
  sl_compositor* c = sl_compositor_create(comm, WIDTH, HEIGHT, SL_RGBA32, "bsbrc");
  if (c == NULL) failed = 1;
  for (int frame = 0; frame < 2 && !failed; ++frame) {
    const int root = frame == 0 ? 0 : ranks - 1;
    if (sl_composite(c, mine, frame == 0 ? order : NULL, root, out) != 0) {
      fprintf(stderr, "rank %d: sl_composite failed: %s\n", world_rank, sl_error(c));
      failed = 1;
    } else if (rank == root) {
      expected(ranks, frame == 0 ? order : rank_order, half, want);
      const float worst = max_difference(out, want);
      printf("C, half %d of %d ranks, frame %d on rank %d: largest difference %g\n", half, ranks, frame, root,
             (double)worst);
      if (worst > 1e-5f) failed = 1;
    }
    /* Only the root checks: every rank of the half learns its verdict before the next call. */
    int half_failed = 0;
    MPI_Allreduce(&failed, &half_failed, 1, MPI_INT, MPI_MAX, comm);
    failed = half_failed;
  }
  /* A bad order is refused on every rank with a message, and the compositor stays usable. */
  if (!failed && ranks > 1) {
    order[0] = order[1];
    if (sl_composite(c, mine, order, 0, out) == 0) failed = 1;
    else if (rank == 0) printf("C, half %d: a bad order is refused: %s\n", half, sl_error(c));
  }
  sl_compositor_destroy(c);

  /* Depth compositing (SL_RGBAZ32): no order, the nearest fragment wins. */
  if (!failed) {
    float* depth_mine = malloc(sizeof(float) * 5 * WIDTH * HEIGHT);
    float* depth_out = malloc(sizeof(float) * 5 * WIDTH * HEIGHT);
    for (int y = 0; y < HEIGHT; ++y)
      for (int x = 0; x < WIDTH; ++x) draw_depth(rank, x, y, depth_mine + 5 * (y * WIDTH + x));
    sl_compositor* d = sl_compositor_create(comm, WIDTH, HEIGHT, SL_RGBAZ32, "radixk-brc");
    if (d == NULL || sl_composite(d, depth_mine, NULL, 0, depth_out) != 0) {
      fprintf(stderr, "rank %d: depth compositing failed: %s\n", world_rank, d ? sl_error(d) : "no compositor");
      failed = 1;
    } else if (rank == 0) {
      failed = !depth_correct(ranks, depth_out);
      printf("C, half %d of %d ranks, depth: %s\n", half, ranks, failed ? "WRONG" : "nearest fragments");
    }
    sl_compositor_destroy(d);
    free(depth_mine);
    free(depth_out);
  }

  int any_failed = 0;
  MPI_Allreduce(&failed, &any_failed, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
  free(mine);
  free(out);
  free(want);
  free(order);
  free(rank_order);
  MPI_Comm_free(&comm);
  MPI_Finalize();
  return any_failed;
}
