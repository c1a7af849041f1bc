// An IceT client of our own, built against Debian's IceT (IceT.h, IceTMPI.h, libvtkIceT*), that
// draws through icetDrawFrame and icetCompositeImage in every mode ParaView does not reach: two
// tiles with floating viewports, collection off, data replication, empty images, pre-rendered
// buffers, the coloured background, z-buffer with and without its depth buffer, ubyte and float
// colour. tests/icet/test_icet_client.py runs it once on stock IceT and once under
// sortlast-icet-run and compares what every rank wrote.
//
//   mpirun -n P icet_client OUT_DIR            every scenario; OUT_DIR/<scenario>.rank<r>.txt
//   mpirun -n P icet_client --errors OUT_DIR   the refusals (sortlast only: stock IceT hangs on some)
//
// Each rank's geometry is an axis-aligned box seen down the z axis through an orthographic
// projection. The draw callback rasterises it itself: for each pixel of the readback viewport it
// maps the pixel centre back through the inverse of the projection and modelview it is given, so
// that IceT's tile and floating-viewport projections change what it draws exactly as they would
// for a real renderer.
#include <IceT.h>
#include <IceTMPI.h>
#include <dlfcn.h>
#include <mpi.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

namespace {

int rank = 0, ranks = 1;
int callbacks = 0;

struct Box {
  double x0, x1, y0, y1, z;  // z: the face towards the viewer
  std::array<float, 4> color;  // premultiplied
};
Box geometry{};

using Matrix = std::array<double, 16>;  // column-major

Matrix multiply(const Matrix& a, const Matrix& b) {
  Matrix c{};
  for (int r = 0; r < 4; ++r)
    for (int k = 0; k < 4; ++k)
      for (int j = 0; j < 4; ++j) c[j * 4 + r] += a[k * 4 + r] * b[j * 4 + k];
  return c;
}

// The inverse of an affine matrix whose upper 3x3 is diagonal (orthographic projections, their
// tile and viewport corrections, translations): enough for this client's views.
Matrix inverse_diagonal(const Matrix& m) {
  Matrix inv{};
  for (int i = 0; i < 3; ++i) {
    inv[i * 4 + i] = 1.0 / m[i * 4 + i];
    inv[12 + i] = -m[12 + i] / m[i * 4 + i];
  }
  inv[15] = 1.0;
  return inv;
}

Matrix ortho(double l, double r, double b, double t, double n, double f) {
  Matrix m{};
  m[0] = 2 / (r - l);
  m[5] = 2 / (t - b);
  m[10] = -2 / (f - n);
  m[12] = -(r + l) / (r - l);
  m[13] = -(t + b) / (t - b);
  m[14] = -(f + n) / (f - n);
  m[15] = 1;
  return m;
}

void draw(const IceTDouble* projection, const IceTDouble* modelview, const IceTFloat* background,
          const IceTInt* viewport, IceTImage result) {
  ++callbacks;
  Matrix p, mv;
  for (int i = 0; i < 16; ++i) p[static_cast<std::size_t>(i)] = projection[i], mv[static_cast<std::size_t>(i)] = modelview[i];
  const Matrix total = multiply(p, mv), inv = inverse_diagonal(total);
  const int w = icetImageGetWidth(result), h = icetImageGetHeight(result);
  const IceTEnum cf = icetImageGetColorFormat(result), df = icetImageGetDepthFormat(result);
  IceTUByte* cub = cf == ICET_IMAGE_COLOR_RGBA_UBYTE ? icetImageGetColorub(result) : nullptr;
  IceTFloat* cfl = cf == ICET_IMAGE_COLOR_RGBA_FLOAT ? icetImageGetColorf(result) : nullptr;
  IceTFloat* depth = df == ICET_IMAGE_DEPTH_FLOAT ? icetImageGetDepthf(result) : nullptr;
  // Garbage outside the readback viewport, which IceT must ignore.
  for (int i = 0; i < w * h; ++i) {
    if (cub) for (int k = 0; k < 4; ++k) cub[4 * i + k] = static_cast<IceTUByte>(97 + k);
    if (cfl) for (int k = 0; k < 4; ++k) cfl[4 * i + k] = 0.37f;
    if (depth) depth[i] = 0.25f;
  }
  const double zndc = total[10] * geometry.z + total[14];
  for (int y = viewport[1]; y < viewport[1] + viewport[3]; ++y)
    for (int x = viewport[0]; x < viewport[0] + viewport[2]; ++x) {
      const double nx = (x + 0.5) / w * 2 - 1, ny = (y + 0.5) / h * 2 - 1;
      const double wx = inv[0] * nx + inv[12], wy = inv[5] * ny + inv[13];
      const bool inside = wx >= geometry.x0 && wx < geometry.x1 && wy >= geometry.y0 && wy < geometry.y1;
      const int i = y * w + x;
      for (int k = 0; k < 4; ++k) {
        const float c = inside ? geometry.color[static_cast<std::size_t>(k)] : background[k];
        if (cub) cub[4 * i + k] = static_cast<IceTUByte>(std::lround(c * 255));
        if (cfl) cfl[4 * i + k] = c;
      }
      if (depth) depth[i] = inside ? static_cast<float>((zndc + 1) / 2) : 1.0f;
    }
}

// Writes what this rank got: the image's size, formats and pixels, the valid pixels, the state a
// client reads, the callbacks made and the error raised.
void write(const std::string& dir, const std::string& name, IceTImage image, IceTEnum error) {
  std::ostringstream out;
  IceTInt vp[4] = {}, tiles = 0, valid[3] = {}, r = -1, n = -1, displayed = -9;
  icetGetIntegerv(ICET_GLOBAL_VIEWPORT, vp);
  icetGetIntegerv(ICET_NUM_TILES, &tiles);
  icetGetIntegerv(ICET_VALID_PIXELS_TILE, &valid[0]);
  icetGetIntegerv(ICET_VALID_PIXELS_OFFSET, &valid[1]);
  icetGetIntegerv(ICET_VALID_PIXELS_NUM, &valid[2]);
  icetGetIntegerv(ICET_RANK, &r);
  icetGetIntegerv(ICET_NUM_PROCESSES, &n);
  icetGetIntegerv(ICET_TILE_DISPLAYED, &displayed);
  IceTDouble composite = -1, render = -1, total = -1;
  icetGetDoublev(ICET_COMPOSITE_TIME, &composite);
  icetGetDoublev(ICET_RENDER_TIME, &render);
  icetGetDoublev(ICET_TOTAL_DRAW_TIME, &total);
  out << "state " << vp[0] << " " << vp[1] << " " << vp[2] << " " << vp[3] << " tiles " << tiles << " rank " << r << " of "
      << n << " displayed " << displayed << "\n";
  out << "valid " << valid[0] << " " << valid[1] << " " << valid[2] << "\n";
  out << "callbacks " << callbacks << " error " << error << "\n";
  out << "times_ok " << (composite >= 0 && render >= 0 && total >= composite ? 1 : 0) << "\n";
  const int w = icetImageGetWidth(image), h = icetImageGetHeight(image);
  const IceTEnum cf = icetImageGetColorFormat(image), df = icetImageGetDepthFormat(image);
  out << "image " << w << " " << h << " " << cf << " " << df << "\n";
  const int first = valid[1], count = (valid[0] >= 0 ? valid[2] : 0);
  if (cf == ICET_IMAGE_COLOR_RGBA_UBYTE) {
    const IceTUByte* c = icetImageGetColorcub(image);
    out << "color";
    for (int i = first; i < first + count; ++i)
      for (int k = 0; k < 4; ++k) out << " " << int(c[4 * i + k]);
    out << "\n";
  } else if (cf == ICET_IMAGE_COLOR_RGBA_FLOAT) {
    const IceTFloat* c = icetImageGetColorcf(image);
    out << "colorf";
    char text[32];
    for (int i = first; i < first + count; ++i)
      for (int k = 0; k < 4; ++k) {
        std::snprintf(text, sizeof text, " %.7g", static_cast<double>(c[4 * i + k]));
        out << text;
      }
    out << "\n";
  }
  if (df == ICET_IMAGE_DEPTH_FLOAT) {
    const IceTFloat* d = icetImageGetDepthcf(image);
    out << "depth";
    char text[32];
    for (int i = first; i < first + count; ++i) {
      std::snprintf(text, sizeof text, " %.7g", static_cast<double>(d[i]));
      out << text;
    }
    out << "\n";
  }
  std::ofstream(dir + "/" + name + ".rank" + std::to_string(rank) + ".txt") << out.str();
}

// The box of rank r: overlapping rectangles across a 0..1 x 0..1 world, nearer for lower r,
// half transparent (blend) or opaque (z-buffer).
Box box_of(int r, bool opaque) {
  const double s = 0.12 * r;
  const float a = opaque ? 1.0f : 0.35f + 0.1f * static_cast<float>(r % 4);
  const float base[3] = {0.2f + 0.15f * static_cast<float>(r % 5), 0.9f - 0.2f * static_cast<float>(r % 4),
                         0.5f + 0.1f * static_cast<float>(r % 3)};
  return {0.05 + s, 0.55 + s, 0.1 + 0.5 * s, 0.7 + 0.4 * s, 0.5 - 0.07 * r, {base[0] * a, base[1] * a, base[2] * a, a}};
}

struct Scenario {
  const char* name;
  std::function<void(const std::string&)> run;
};

IceTContext context = nullptr;

// A fresh context for each scenario, on MPI_COMM_WORLD.
void fresh() {
  if (context) icetDestroyContext(context);
  IceTCommunicator comm = icetCreateMPICommunicator(MPI_COMM_WORLD);
  context = icetCreateContext(comm);
  icetDestroyMPICommunicator(comm);
  icetDiagnostics(ICET_DIAG_ERRORS | ICET_DIAG_ALL_NODES);
  icetDrawCallback(draw);
  icetStrategy(ICET_STRATEGY_SEQUENTIAL);
  callbacks = 0;
}

std::vector<IceTInt> back_to_front_order() {
  std::vector<IceTInt> order;
  for (int r = ranks - 1; r >= 0; --r) order.push_back(r);  // the nearest box (highest rank) in front
  return order;
}

// One frame of the view over [0, 1]^2 (a little more), after `setup`.
IceTImage frame(const Box& box, const float* background, bool bounds = true) {
  geometry = box;
  if (bounds) icetBoundingBoxd(box.x0, box.x1, box.y0, box.y1, box.z - 0.01, box.z);
  const Matrix projection = ortho(-0.1, 1.2, -0.05, 1.3, -1.0, 1.0), modelview = ortho(-1, 1, -1, 1, 1, -1);
  return icetDrawFrame(projection.data(), modelview.data(), background);
}

std::vector<Scenario> scenarios() {
  static const float transparent[4] = {0, 0, 0, 0}, colored[4] = {0.2f, 0.3f, 0.4f, 1.0f};
  std::vector<Scenario> list;
  auto one_tile = [](IceTEnum color, IceTEnum depth, IceTEnum mode) {
    icetResetTiles();
    icetAddTile(0, 0, 64, 48, 0);
    icetSetColorFormat(color);
    icetSetDepthFormat(depth);
    icetCompositeMode(mode);
  };
  list.push_back({"blend_ubyte_ordered", [=](const std::string& dir) {
                    one_tile(ICET_IMAGE_COLOR_RGBA_UBYTE, ICET_IMAGE_DEPTH_NONE, ICET_COMPOSITE_MODE_BLEND);
                    icetEnable(ICET_ORDERED_COMPOSITE);
                    icetCompositeOrder(back_to_front_order().data());
                    write(dir, "blend_ubyte_ordered", frame(box_of(rank, false), transparent), icetGetError());
                  }});
  list.push_back({"blend_float_background", [=](const std::string& dir) {
                    one_tile(ICET_IMAGE_COLOR_RGBA_FLOAT, ICET_IMAGE_DEPTH_NONE, ICET_COMPOSITE_MODE_BLEND);
                    icetEnable(ICET_ORDERED_COMPOSITE);
                    icetEnable(ICET_CORRECT_COLORED_BACKGROUND);
                    icetCompositeOrder(back_to_front_order().data());
                    icetSingleImageStrategy(ICET_SINGLE_IMAGE_STRATEGY_BSWAP);
                    write(dir, "blend_float_background", frame(box_of(rank, false), colored), icetGetError());
                  }});
  list.push_back({"blend_ubyte_background", [=](const std::string& dir) {
                    one_tile(ICET_IMAGE_COLOR_RGBA_UBYTE, ICET_IMAGE_DEPTH_NONE, ICET_COMPOSITE_MODE_BLEND);
                    icetEnable(ICET_CORRECT_COLORED_BACKGROUND);
                    write(dir, "blend_ubyte_background", frame(box_of(rank, false), colored), icetGetError());
                  }});
  list.push_back({"zbuffer_depth", [=](const std::string& dir) {
                    one_tile(ICET_IMAGE_COLOR_RGBA_UBYTE, ICET_IMAGE_DEPTH_FLOAT, ICET_COMPOSITE_MODE_Z_BUFFER);
                    icetDisable(ICET_COMPOSITE_ONE_BUFFER);
                    write(dir, "zbuffer_depth", frame(box_of(rank, true), colored), icetGetError());
                  }});
  list.push_back({"zbuffer_one_buffer_float", [=](const std::string& dir) {
                    one_tile(ICET_IMAGE_COLOR_RGBA_FLOAT, ICET_IMAGE_DEPTH_FLOAT, ICET_COMPOSITE_MODE_Z_BUFFER);
                    write(dir, "zbuffer_one_buffer_float", frame(box_of(rank, true), transparent), icetGetError());
                  }});
  list.push_back({"zbuffer_depth_only", [=](const std::string& dir) {
                    one_tile(ICET_IMAGE_COLOR_NONE, ICET_IMAGE_DEPTH_FLOAT, ICET_COMPOSITE_MODE_Z_BUFFER);
                    write(dir, "zbuffer_depth_only", frame(box_of(rank, true), transparent), icetGetError());
                  }});
  list.push_back({"two_tiles_zbuffer_floating", [=](const std::string& dir) {
                    icetResetTiles();
                    icetAddTile(0, 0, 40, 48, 0);
                    icetAddTile(40, 0, 40, 48, ranks - 1);
                    icetSetColorFormat(ICET_IMAGE_COLOR_RGBA_UBYTE);
                    icetSetDepthFormat(ICET_IMAGE_DEPTH_FLOAT);
                    icetCompositeMode(ICET_COMPOSITE_MODE_Z_BUFFER);
                    icetDisable(ICET_COMPOSITE_ONE_BUFFER);
                    write(dir, "two_tiles_zbuffer_floating", frame(box_of(rank, true), colored), icetGetError());
                  }});
  list.push_back({"two_tiles_blend_no_floating", [=](const std::string& dir) {
                    icetResetTiles();
                    icetAddTile(0, 0, 40, 48, ranks - 1);
                    icetAddTile(40, 0, 40, 48, 0);
                    icetSetColorFormat(ICET_IMAGE_COLOR_RGBA_UBYTE);
                    icetSetDepthFormat(ICET_IMAGE_DEPTH_NONE);
                    icetCompositeMode(ICET_COMPOSITE_MODE_BLEND);
                    icetDisable(ICET_FLOATING_VIEWPORT);
                    icetEnable(ICET_ORDERED_COMPOSITE);
                    icetCompositeOrder(back_to_front_order().data());
                    icetStrategy(ICET_STRATEGY_REDUCE);
                    write(dir, "two_tiles_blend_no_floating", frame(box_of(rank, false), transparent), icetGetError());
                  }});
  list.push_back({"larger_physical_size", [=](const std::string& dir) {
                    one_tile(ICET_IMAGE_COLOR_RGBA_UBYTE, ICET_IMAGE_DEPTH_FLOAT, ICET_COMPOSITE_MODE_Z_BUFFER);
                    icetPhysicalRenderSize(80, 60);
                    icetDisable(ICET_COMPOSITE_ONE_BUFFER);
                    write(dir, "larger_physical_size", frame(box_of(rank, true), transparent), icetGetError());
                  }});
  list.push_back({"collect_off", [=](const std::string& dir) {
                    one_tile(ICET_IMAGE_COLOR_RGBA_UBYTE, ICET_IMAGE_DEPTH_NONE, ICET_COMPOSITE_MODE_BLEND);
                    icetEnable(ICET_ORDERED_COMPOSITE);
                    icetCompositeOrder(back_to_front_order().data());
                    icetDisable(ICET_COLLECT_IMAGES);
                    write(dir, "collect_off", frame(box_of(rank, false), transparent), icetGetError());
                  }});
  list.push_back({"replicated_data", [=](const std::string& dir) {
                    one_tile(ICET_IMAGE_COLOR_RGBA_UBYTE, ICET_IMAGE_DEPTH_FLOAT, ICET_COMPOSITE_MODE_Z_BUFFER);
                    icetDataReplicationGroupColor(1);
                    icetDisable(ICET_COMPOSITE_ONE_BUFFER);
                    write(dir, "replicated_data", frame(box_of(0, true), transparent), icetGetError());
                  }});
  list.push_back({"empty_images_rendered", [=](const std::string& dir) {
                    one_tile(ICET_IMAGE_COLOR_RGBA_UBYTE, ICET_IMAGE_DEPTH_FLOAT, ICET_COMPOSITE_MODE_Z_BUFFER);
                    icetEnable(ICET_RENDER_EMPTY_IMAGES);
                    Box b = box_of(rank, true);
                    if (rank % 2 == 1) b.x0 += 5, b.x1 += 5;  // off the screen
                    write(dir, "empty_images_rendered", frame(b, transparent), icetGetError());
                  }});
  list.push_back({"no_bounds", [=](const std::string& dir) {
                    one_tile(ICET_IMAGE_COLOR_RGBA_UBYTE, ICET_IMAGE_DEPTH_NONE, ICET_COMPOSITE_MODE_BLEND);
                    icetBoundingVertices(0, ICET_VOID, 0, 0, nullptr);
                    write(dir, "no_bounds", frame(box_of(rank, false), transparent, false), icetGetError());
                  }});
  list.push_back({"prerendered", [=](const std::string& dir) {
                    one_tile(ICET_IMAGE_COLOR_RGBA_UBYTE, ICET_IMAGE_DEPTH_FLOAT, ICET_COMPOSITE_MODE_Z_BUFFER);
                    icetDisable(ICET_COMPOSITE_ONE_BUFFER);
                    // The rank's image drawn beforehand, with the identity view; only its lower
                    // left 50 x 40 pixels are valid.
                    std::vector<IceTUByte> color(64 * 48 * 4);
                    std::vector<IceTFloat> depth(64 * 48);
                    for (int i = 0; i < 64 * 48; ++i) {
                      const int x = i % 64, y = i / 64;
                      const bool in = x >= 3 * rank && x < 30 + 3 * rank && y >= 2 * rank && y < 35;
                      for (int k = 0; k < 4; ++k) color[4 * i + k] = in ? static_cast<IceTUByte>(40 * rank + 30 * k) : 7;
                      color[4 * i + 3] = in ? 255 : 7;
                      depth[i] = in ? 0.9f - 0.1f * static_cast<float>(rank % 7) : 1.0f;
                    }
                    const IceTInt valid[4] = {0, 0, 50, 40};
                    IceTImage image = icetCompositeImage(color.data(), depth.data(), valid, nullptr, nullptr, transparent);
                    write(dir, "prerendered", image, icetGetError());
                  }});
  return list;
}

// The refusals: each must raise an IceT error on every rank, and the frame after a refusal that
// every rank shares must still draw. One line per check on rank 0: "check <name> <ok|FAILED>".
int errors(const std::string& dir) {
  int failed = 0;
  auto agreed = [&](const char* name, bool mine) {
    int ok = mine ? 1 : 0, all = 0;
    MPI_Allreduce(&ok, &all, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
    if (rank == 0) std::printf("check %s %s\n", name, all ? "ok" : "FAILED");
    failed += all ? 0 : 1;
  };
  static const float transparent[4] = {0, 0, 0, 0};
  fresh();
  icetResetTiles();
  icetAddTile(0, 0, 64, 48, 0);
  icetCompositeMode(ICET_COMPOSITE_MODE_BLEND);
  icetSetDepthFormat(ICET_IMAGE_DEPTH_NONE);
  // A composite order that is not a permutation.
  std::vector<IceTInt> bad(static_cast<std::size_t>(ranks), ranks);  // no rank has that number
  icetCompositeOrder(bad.data());
  agreed("bad_composite_order", icetGetError() == ICET_INVALID_VALUE);
  // The same, on the last rank alone: the frame fails on every rank instead of hanging.
  icetEnable(ICET_ORDERED_COMPOSITE);
  std::vector<IceTInt> order = back_to_front_order();
  if (rank == ranks - 1 && ranks > 1) std::swap(order[0], order[1]);
  icetCompositeOrder(order.data());
  icetGetError();
  IceTImage image = frame(box_of(rank, false), transparent);
  agreed("orders_differ_between_ranks", ranks == 1 || (icetGetError() != ICET_NO_ERROR && icetImageIsNull(image)));
  // One rank without a draw callback.
  icetCompositeOrder(back_to_front_order().data());
  if (rank == 0) icetDrawCallback(nullptr);
  image = frame(box_of(rank, false), transparent);
  agreed("no_callback_on_rank_0", icetGetError() == ICET_INVALID_OPERATION && icetImageIsNull(image));
  icetDrawCallback(draw);
  // Blend with a depth buffer, which IceT refuses too.
  icetSetDepthFormat(ICET_IMAGE_DEPTH_FLOAT);
  image = frame(box_of(rank, false), transparent);
  agreed("blend_with_depth", icetGetError() == ICET_INVALID_VALUE && icetImageIsNull(image));
  icetSetDepthFormat(ICET_IMAGE_DEPTH_NONE);
  // After every refusal, a good frame still draws.
  image = frame(box_of(rank, false), transparent);
  agreed("good_frame_after_refusals", icetGetError() == ICET_NO_ERROR && (rank != 0 || icetImageGetWidth(image) == 64));
  // A developer function sortlast does not implement: an IceT error naming it, and no crash.
  using Null = void* (*)();
  auto null_image = reinterpret_cast<Null>(dlsym(RTLD_DEFAULT, "icetSparseImageNull"));
  if (null_image) null_image();
  agreed("unimplemented_function", null_image != nullptr && icetGetError() == ICET_INVALID_OPERATION);
  std::ofstream(dir + "/errors.rank" + std::to_string(rank) + ".txt") << "failed " << failed << "\n";
  return failed;
}

}  // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  int code = 0;
  if (argc == 3 && std::string(argv[1]) == "--errors") {
    code = errors(argv[2]) ? 1 : 0;
  } else if (argc == 2) {
    for (const Scenario& s : scenarios()) {
      fresh();
      s.run(argv[1]);
    }
  } else {
    if (rank == 0) std::fprintf(stderr, "usage: icet_client [--errors] OUT_DIR\n");
    code = 2;
  }
  if (context) icetDestroyContext(context);
  MPI_Finalize();
  return code;
}
