/* mpirun -n 4 ./minimal_c: each rank draws a half-transparent square, rank 0 gets the composite. */
#include <stdio.h>
#include <stdlib.h>

#include <sortlast/sortlast.h>

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  enum { W = 64, H = 48 };
  float* image = calloc(4 * W * H, sizeof(float)); /* premultiplied RGBA, blank */
  float* out = malloc(4 * W * H * sizeof(float));
  for (int y = 8; y < 40; ++y)
    for (int x = 4 * rank; x < 4 * rank + 32 && x < W; ++x) {
      float* p = image + 4 * (y * W + x);
      p[0] = 0.5f, p[1] = 0.1f * (float)rank, p[2] = 0.0f, p[3] = 0.5f;
    }
  sl_compositor* c = sl_compositor_create(MPI_COMM_WORLD, W, H, SL_RGBA32, "bsbrc");
  int rc = c == NULL;
  if (!rc && sl_composite(c, image, NULL, 0, out) != 0) { /* NULL order: rank 0 in front */
    fprintf(stderr, "%s\n", sl_error(c));
    rc = 1;
  }
  if (!rc && rank == 0) printf("pixel (20, 20): %g %g %g %g\n", out[4 * (20 * W + 20)], out[4 * (20 * W + 20) + 1],
                               out[4 * (20 * W + 20) + 2], out[4 * (20 * W + 20) + 3]);
  sl_compositor_destroy(c);
  free(image);
  free(out);
  MPI_Finalize();
  return rc;
}
