/* The C rendering API from C: every rank renders its block of a grid over a field it computes
 * itself; the frame equals, within 1/255, the one rank 0 renders alone of the whole field; a
 * brick given with a ghost layer renders exactly alike; and bad bricks (overlapping, a NULL
 * brick, NULL voxels) make sl_renderer_create return NULL on every rank; the frame is written
 * as a PNG file. */
#define _POSIX_C_SOURCE 200809L /* getpid */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <sortlast/sortlast.h>

enum { NX = 30, NY = 26, NZ = 22, W = 48, H = 40 };

static float field(long long x, long long y, long long z) {
  const double dx = (double)x - 14.5, dy = (double)y - 12.0, dz = (double)z - 10.5;
  return (float)exp(-(dx * dx + dy * dy + dz * dz) / 60.0) + 0.3f * (float)sin(0.4 * (double)x);
}

/* The voxels of [lo - ghost, hi + ghost) clipped to the volume, x fastest. */
static float* brick_voxels(const long long lo[3], const long long hi[3], int ghost) {
  const long long dims[3] = {NX, NY, NZ};
  long long a[3], b[3];
  for (int k = 0; k < 3; ++k) {
    a[k] = lo[k] - ghost < 0 ? 0 : lo[k] - ghost;
    b[k] = hi[k] + ghost > dims[k] ? dims[k] : hi[k] + ghost;
  }
  float* v = malloc(sizeof(float) * (size_t)((b[0] - a[0]) * (b[1] - a[1]) * (b[2] - a[2]) + 1));
  size_t i = 0;
  for (long long z = a[2]; z < b[2]; ++z)
    for (long long y = a[1]; y < b[1]; ++y)
      for (long long x = a[0]; x < b[0]; ++x) v[i++] = field(x, y, z);
  return v;
}

static const char* kTransfer =
    "{\"domain\": \"normalized\", \"opacity\": [[0, 0], [0.5, 0.05], [1, 0.6]],"
    " \"color\": [[0, 0.2, 0.4, 1], [1, 1, 0.8, 0.2]], \"shading\": {\"ambient\": 0.3, \"diffuse\": 0.7}}";

static int failures = 0;
static void check(int ok, const char* what, int rank) {
  if (!ok) {
    fprintf(stderr, "[rank %d] failed: %s\n", rank, what);
    ++failures;
  }
}

/* Whether sl_renderer_create returned NULL on every rank (1), on none (0) or on some (-1). */
static int null_everywhere(sl_renderer* r, MPI_Comm comm) {
  int mine = r == NULL, all = 0, any = 0;
  MPI_Allreduce(&mine, &all, 1, MPI_INT, MPI_LAND, comm);
  MPI_Allreduce(&mine, &any, 1, MPI_INT, MPI_LOR, comm);
  return all ? 1 : (any ? -1 : 0);
}

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  int blocks[3] = {0, 0, 0};
  MPI_Dims_create(size, 3, blocks);
  const long long dims[3] = {NX, NY, NZ};
  const int coord[3] = {rank % blocks[0], rank / blocks[0] % blocks[1], rank / (blocks[0] * blocks[1])};
  sl_brick brick;
  memset(&brick, 0, sizeof brick);
  brick.type = SL_FLOAT32;
  for (int k = 0; k < 3; ++k) {
    brick.lo[k] = dims[k] * coord[k] / blocks[k];
    brick.hi[k] = dims[k] * (coord[k] + 1) / blocks[k];
    brick.global_dims[k] = dims[k];
  }
  brick.spacing[0] = 1.0;
  brick.spacing[1] = 1.2;
  brick.spacing[2] = 0.9;
  float* mine = brick_voxels(brick.lo, brick.hi, 0);
  brick.voxels = mine;
  float* frame = malloc(sizeof(float) * W * H * 4);
  float* again = malloc(sizeof(float) * W * H * 4);

  sl_renderer* r = sl_renderer_create(MPI_COMM_WORLD, &brick, W, H, kTransfer, NULL, 1);
  check(null_everywhere(r, MPI_COMM_WORLD) == 0, "a renderer of the grid", rank);
  check(sl_render(r, 35, 20, 1, 0, 0, frame) == 0, sl_renderer_error(r), rank);
  check(sl_renderer_frame_seconds(r) > 0 || rank != 0, "the frame's time on the root", rank);

  /* A brick with one ghost layer given: exactly the same frame. */
  float* ghosted = brick_voxels(brick.lo, brick.hi, 1);
  sl_brick with_ghost = brick;
  with_ghost.voxels = ghosted;
  with_ghost.ghost = 1;
  sl_renderer* g = sl_renderer_create(MPI_COMM_WORLD, &with_ghost, W, H, kTransfer, NULL, 1);
  check(sl_render(g, 35, 20, 1, 0, 0, again) == 0, sl_renderer_error(g), rank);
  if (rank == 0) check(memcmp(frame, again, sizeof(float) * W * H * 4) == 0, "ghost layers given equal exchanged", rank);
  sl_renderer_destroy(g);

  /* The whole field as one brick on rank 0 alone. */
  if (rank == 0) {
    sl_brick whole = brick;
    for (int k = 0; k < 3; ++k) {
      whole.lo[k] = 0;
      whole.hi[k] = dims[k];
    }
    float* all = brick_voxels(whole.lo, whole.hi, 0);
    whole.voxels = all;
    sl_renderer* one = sl_renderer_create(MPI_COMM_SELF, &whole, W, H, kTransfer, NULL, 1);
    check(one != NULL && sl_render(one, 35, 20, 1, 0, 0, again) == 0, "the single-brick frame", rank);
    double worst = 0, total = 0;
    for (int i = 0; i < W * H * 4; ++i) {
      const double d = fabs((double)frame[i] - (double)again[i]);
      worst = d > worst ? d : worst;
      total += again[i];
    }
    check(worst <= 1.0 / 255, "the grid's frame within 1/255 of the single brick's", rank);
    check(total > 1.0, "a frame that is not blank", rank);
    printf("%d ranks (%dx%dx%d): largest difference %.6f\n", size, blocks[0], blocks[1], blocks[2], worst);
    sl_renderer_destroy(one);
    free(all);
  }

  /* The voxels change: update() reads them again (here, the same field: the same frame). */
  check(sl_renderer_update(r, mine) == 0, sl_renderer_error(r), rank);
  check(sl_render(r, 35, 20, 1, 0, 0, again) == 0, sl_renderer_error(r), rank);
  if (rank == 0) check(memcmp(frame, again, sizeof(float) * W * H * 4) == 0, "the same frame after update", rank);
  if (rank == 0) {
    /* The frame as a PNG file, and the refusals of NULL arguments and unwritable paths. */
    char path[64];
    snprintf(path, sizeof path, "/tmp/sortlast_c_test_%d.png", (int)getpid());
    check(sl_renderer_write_png(r, path, frame) == 0, sl_renderer_error(r), rank);
    FILE* f = fopen(path, "rb");
    unsigned char magic[8] = {0};
    check(f != NULL && fread(magic, 1, 8, f) == 8 && memcmp(magic, "\x89PNG\r\n\x1a\n", 8) == 0,
          "sl_renderer_write_png writes a PNG file", rank);
    if (f != NULL) fclose(f);
    remove(path);
    check(sl_renderer_write_png(r, NULL, frame) != 0 && strstr(sl_renderer_error(r), "path is NULL") != NULL,
          "a NULL path is refused by name", rank);
    check(sl_renderer_write_png(r, path, NULL) != 0 && strstr(sl_renderer_error(r), "pixels are NULL") != NULL,
          "NULL pixels are refused by name", rank);
    check(sl_renderer_write_png(r, "/no/such/folder/frame.png", frame) != 0 &&
              strstr(sl_renderer_error(r), "/no/such/folder/frame.png") != NULL,
          "an unwritable path is refused, naming it", rank);
  }
  check(sl_render(r, 35, 20, -1, 0, 0, again) != 0, "a negative zoom is refused", rank);
  check(strstr(sl_renderer_error(r), "zoom") != NULL, "the message names the zoom", rank);

  /* The settings per frame. Half the size: a frame of (W/2) x (H/2) pixels, which rank 0 holds
   * against the same renderer's own at full size, sampled 2:1 (not equal; both not blank). */
  int w = 0, h = 0;
  check(sl_renderer_set_size(r, W / 2, H / 2) == 0, sl_renderer_error(r), rank);
  check(sl_renderer_get_size(r, &w, &h) == 0 && w == W / 2 && h == H / 2, "the size set", rank);
  for (int i = 0; i < W * H * 4; ++i) again[i] = -1;
  check(sl_render(r, 35, 20, 1, 0, 0, again) == 0, sl_renderer_error(r), rank);
  if (rank == 0) {
    double total = 0;
    for (int i = 0; i < (W / 2) * (H / 2) * 4; ++i) total += again[i];
    check(total > 0.25, "a half-size frame that is not blank", rank);
    check(again[(W / 2) * (H / 2) * 4] == -1, "a half-size frame writes (W/2) x (H/2) pixels only", rank);
  }
  check(sl_renderer_set_size(r, 0, H) != 0, "a zero width is refused", rank);
  check(strstr(sl_renderer_error(r), "image size 0x40") != NULL, "the message names the size", rank);
  check(sl_renderer_set_size(r, W, H) == 0, sl_renderer_error(r), rank);
  /* Another method, then threads: the same frame as before (bsbrc, one thread). */
  check(sl_renderer_set_method(r, "bs") == 0, sl_renderer_error(r), rank);
  check(sl_renderer_set_threads(r, 2) == 0, sl_renderer_error(r), rank);
  check(sl_renderer_get_threads(r) == 2, "the threads set", rank);
  check(sl_render(r, 35, 20, 1, 0, 0, again) == 0, sl_renderer_error(r), rank);
  if (rank == 0) {
    double worst = 0;
    for (int i = 0; i < W * H * 4; ++i) worst = fmax(worst, fabs((double)frame[i] - (double)again[i]));
    check(worst <= 1e-5, "bs with 2 threads equals bsbrc with 1", rank);
  }
  check(sl_renderer_set_method(r, "no-such-method") != 0, "an unknown method is refused", rank);
  check(strstr(sl_renderer_error(r), "unknown method 'no-such-method'") != NULL, "the message names the method", rank);
  check(sl_renderer_set_method(r, rank == size - 1 ? NULL : "bs") != 0, "a NULL method on one rank is refused", rank);
  check(strstr(sl_renderer_error(r), "NULL method") != NULL, "the message names the NULL method", rank);
  check(sl_renderer_set_threads(r, -3) != 0 && strstr(sl_renderer_error(r), "threads must be in 0..1024") != NULL,
        "negative threads are refused", rank);
  /* Any setting of the table by name: 8-bit compositing and a finer step, read back as set. */
  char text[32];
  check(sl_renderer_set(r, "format", "rgba8") == 0 && sl_renderer_set(r, "step", "0.25") == 0, sl_renderer_error(r),
        rank);
  check(sl_renderer_get(r, "step", text, sizeof text) == 4 && strcmp(text, "0.25") == 0, "step reads back as set", rank);
  check(sl_render(r, 35, 20, 1, 0, 0, again) == 0, sl_renderer_error(r), rank);
  if (rank == 0) {
    double worst = 0;
    for (int i = 0; i < W * H * 4; ++i) worst = fmax(worst, fabs(again[i] * 255.0 - round(again[i] * 255.0)));
    check(worst <= 1e-3, "an rgba8 frame holds 8-bit values", rank);
  }
  check(sl_renderer_set(r, "step", rank == 0 ? "0" : "0.5") != 0 && strstr(sl_renderer_error(r), "step must be in") != NULL,
        "a bad step on rank 0 is refused on every rank", rank);
  check(sl_renderer_set(r, "colour", "red") != 0 && strstr(sl_renderer_error(r), "unknown setting 'colour'") != NULL,
        "an unknown setting is refused", rank);
  check(sl_renderer_get(r, "step", text, 2) == -1, "too little room is refused", rank);
  check(sl_renderer_set(r, "format", "rgba32") == 0 && sl_renderer_set(r, "step", "0.5") == 0, sl_renderer_error(r),
        rank);
  /* What is shown: gradient opacity 0 everywhere leaves nothing; a clip box and a bad clip plane. */
  check(sl_renderer_set(r, "gradient_opacity", "0,0,1e9,0") == 0, sl_renderer_error(r), rank);
  check(sl_render(r, 35, 20, 1, 0, 0, again) == 0, sl_renderer_error(r), rank);
  if (rank == 0) {
    double most = 0;
    for (int i = 0; i < W * H; ++i) most = fmax(most, again[4 * i + 3]);
    check(most == 0, "gradient opacity 0 everywhere leaves a blank frame", rank);
  }
  check(sl_renderer_set(r, "gradient_opacity", "") == 0 && sl_renderer_set(r, "clip_box", "0,1,0,1,0,1") == 0 &&
            sl_renderer_get(r, "clip_box", text, sizeof text) > 0 && strcmp(text, "0,1,0,1,0,1") == 0,
        "a clip box reads back as set", rank);
  check(sl_renderer_set(r, "clip_planes", "0,0,0,1") != 0 && strstr(sl_renderer_error(r), "non-zero normal") != NULL,
        "a clip plane without a normal is refused on every rank", rank);
  check(sl_renderer_set(r, "clip_box", "") == 0, sl_renderer_error(r), rank);
  /* Every option through sl_options: an opaque black background. */
  sl_options* o = sl_options_create();
  const double black[4] = {0, 0, 0, 1};
  sl_options_set_method(o, "bsbrc");
  sl_options_set_background(o, black, 4);
  check(sl_renderer_set_options(r, o) == 0, sl_renderer_error(r), rank);
  check(sl_render(r, 35, 20, 1, 0, 0, again) == 0, sl_renderer_error(r), rank);
  if (rank == 0) {
    double worst = 0;
    for (int i = 0; i < W * H; ++i) worst = fmax(worst, fabs((double)again[4 * i + 3] - 1.0));
    check(worst <= 1e-6, "an opaque background behind every pixel", rank);
  }
  sl_options_set_wire(o, rank == 0 ? NULL : "native"); /* a setter's refusal on rank 0 */
  check(sl_renderer_set_options(r, o) != 0, "options a setter refused are refused", rank);
  check(strstr(sl_renderer_error(r), "sl_options_set_wire was given a NULL string") != NULL,
        "the message names the setter", rank);
  sl_options_destroy(o);
  check(sl_renderer_set_options(r, NULL) == 0, sl_renderer_error(r), rank); /* the defaults */
  check(sl_renderer_set_size(NULL, W, H) != 0, "a NULL renderer is refused", rank);
  sl_renderer_destroy(r);

  /* Bad bricks: NULL on every rank, none hanging. */
  sl_brick bad = brick;
  if (rank == size - 1) bad.voxels = NULL;
  check(null_everywhere(sl_renderer_create(MPI_COMM_WORLD, &bad, W, H, NULL, NULL, 1), MPI_COMM_WORLD) == 1,
        "NULL voxels refused everywhere", rank);
  check(null_everywhere(sl_renderer_create(MPI_COMM_WORLD, rank == 0 ? NULL : &brick, W, H, NULL, NULL, 1),
                        MPI_COMM_WORLD) == 1,
        "a NULL brick refused everywhere", rank);
  bad = brick;
  if (rank == 0) bad.hi[2] += 1;
  check(null_everywhere(sl_renderer_create(MPI_COMM_WORLD, &bad, W, H, NULL, NULL, 1), MPI_COMM_WORLD) == 1,
        "overlapping or outside boxes refused everywhere", rank);

  free(mine);
  free(ghosted);
  free(frame);
  free(again);
  int all_failures = 0;
  MPI_Allreduce(&failures, &all_failures, 1, MPI_INT, MPI_SUM, MPI_COMM_WORLD);
  MPI_Finalize();
  return all_failures == 0 ? 0 : 1;
}
