// The public Renderer over the caller's bricks, at any process count: grid decompositions of the
// caller's (even and uneven, MPI_Dims_create's and fixed ones) render within 1/255 of the
// single-brick image and of the k-d bricks of `sortlast render` for the same volume and view;
// bricks given with a ghost layer render exactly as bricks without one; ranks with nothing to
// show sit compositing out; bad layouts get one message on every rank.
#include <gtest/gtest.h>
#include <mpi.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <unistd.h>

#include "mpi_world.hpp"
#include "sortlast/io/png.hpp"
#include "sortlast/render.hpp"
#include "sortlast/render/camera.hpp"
#include "sortlast/render/raycast.hpp"
#include "sortlast/render/transfer_function.hpp"
#include "sortlast/volume/load.hpp"
#include "sortlast/volume/synthetic.hpp"

namespace sortlast {
namespace {

namespace sl = sortlast::api;

using test::world_rank;
using test::world_size;

Volume test_volume() {
  Volume v = make_marschner_lobb({33, 31, 29});
  v.spacing = {1.0, 1.1, 1.3};
  return v;
}

// The cuts of n voxels into k parts; `uneven` makes the first part about half the others.
std::vector<std::int64_t> cuts(std::int64_t n, int k, bool uneven) {
  std::vector<std::int64_t> c{0};
  const double weight_first = uneven ? 0.5 : 1.0, total = weight_first + (k - 1);
  double at = 0;
  for (int i = 0; i < k; ++i) {
    at += i == 0 ? weight_first : 1.0;
    c.push_back(i + 1 == k ? n : static_cast<std::int64_t>(std::lround(static_cast<double>(n) * at / total)));
  }
  return c;
}

// Rank `rank`'s block of a grid of `blocks` (x fastest) over `dims`.
sl::Box grid_box(const Dims3& dims, const std::array<int, 3>& blocks, int rank, bool uneven) {
  const int coord[3] = {rank % blocks[0], rank / blocks[0] % blocks[1], rank / (blocks[0] * blocks[1])};
  sl::Box box;
  for (std::size_t a = 0; a < 3; ++a) {
    const std::vector<std::int64_t> c = cuts(dims[a], blocks[a], uneven);
    box.lo[a] = c[static_cast<std::size_t>(coord[a])];
    box.hi[a] = c[static_cast<std::size_t>(coord[a]) + 1];
  }
  return box;
}

// The voxels of `box` grown by `ghost` (clipped), x fastest.
std::vector<float> brick_voxels(const Volume& v, const sl::Box& box, int ghost) {
  std::vector<float> out;
  std::int64_t lo[3], hi[3];
  for (std::size_t a = 0; a < 3; ++a) {
    lo[a] = std::max<std::int64_t>(0, box.lo[a] - ghost);
    hi[a] = std::min<std::int64_t>(v.dims[a], box.hi[a] + ghost);
  }
  for (std::int64_t z = lo[2]; z < hi[2]; ++z)
    for (std::int64_t y = lo[1]; y < hi[1]; ++y)
      for (std::int64_t x = lo[0]; x < hi[0]; ++x) out.push_back(v.at(x, y, z));
  return out;
}

sl::RenderSettings settings() {
  sl::RenderSettings s;
  s.width = 64;
  s.height = 56;
  s.transfer = "mri";
  s.threads = 1;
  return s;
}

sl::BrickSource source_of(const Volume& v, const sl::Box& box, const std::vector<float>& voxels, int ghost) {
  sl::BrickSource src;
  src.voxels = voxels.data();
  src.type = sl::VoxelType::float32;
  src.box = box;
  src.global_dims = v.dims;
  src.spacing = v.spacing;
  src.ghost = ghost;
  return src;
}

// The single-brick image of `v` for `view` at width x height.
Image<RGBA32> reference_image(const Volume& v, const sl::View& view, std::int64_t width = 64, std::int64_t height = 56) {
  const TransferFunction tf = parse_transfer_function(transfer_function_text("mri"), "mri");
  RenderOptions options;
  const Camera camera = make_camera({view.azimuth, view.elevation, view.zoom, view.perspective},
                                    VolumeFrame{v.dims, v.spacing}, width, height);
  return render_volume(v, tf, camera, options);
}

// The largest channel difference between the frame on rank 0 and the single-brick image.
double difference_from_reference(const sl::RenderedFrame& frame, const Volume& v, const sl::View& view,
                                 std::int64_t width = 64, std::int64_t height = 56) {
  const Image<RGBA32> reference = reference_image(v, view, width, height);
  EXPECT_EQ(frame.pixels.size(), static_cast<std::size_t>(reference.pixel_count() * 4));
  double worst = 0;
  for (std::size_t i = 0; i < frame.pixels.size(); ++i)
    worst = std::max(worst, static_cast<double>(std::fabs(frame.pixels[i] - reference.data()[i / 4].c[i % 4])));
  return worst;
}

void check_grid(const std::array<int, 3>& blocks, bool uneven) {
  const Volume v = test_volume();
  const sl::Box box = grid_box(v.dims, blocks, world_rank(), uneven);
  const std::vector<float> voxels = brick_voxels(v, box, 0);
  sl::Renderer renderer(MPI_COMM_WORLD, source_of(v, box, voxels, 0), settings());
  for (const sl::View view : {sl::View{}, sl::View{35, 20, 1, false}, sl::View{200, -40, 1.3, false},
                              sl::View{120, 30, 1, true}}) {
    const sl::RenderedFrame frame = renderer.render(view);
    if (world_rank() == 0) {
      EXPECT_LE(difference_from_reference(frame, v, view), 1.0 / 255) << "azimuth " << view.azimuth;
      EXPECT_GT(renderer.stats().t_frame, 0.0);
    } else {
      EXPECT_TRUE(frame.pixels.empty());
    }
  }
}

// The blocks of a grid of P ranks: the fixed ones of the issue where they fit, else MPI's.
std::array<int, 3> blocks_for(int p) {
  switch (p) {
    case 2: return {1, 1, 2};
    case 4: return {1, 2, 2};
    case 6: return {3, 1, 2};
    case 8: return {2, 2, 2};
    default: {
      int d[3] = {0, 0, 0};
      MPI_Dims_create(p, 3, d);
      return {d[0], d[1], d[2]};
    }
  }
}

TEST(Renderer, GridBricksMatchTheWholeVolume) { check_grid(blocks_for(world_size()), false); }

TEST(Renderer, UnevenGridBricksMatchTheWholeVolume) { check_grid(blocks_for(world_size()), true); }

TEST(Renderer, SlabsAlongEachAxisMatchTheWholeVolume) {
  for (int axis = 0; axis < 3; ++axis) {
    std::array<int, 3> blocks{1, 1, 1};
    blocks[static_cast<std::size_t>(axis)] = world_size();
    check_grid(blocks, true);
  }
}

TEST(Renderer, GridBricksMatchTheKdBricksOfSortlastRender) {
  // The same volume as the caller's grid and as `sortlast render --volume` reads it (k-d bricks).
  const Volume v = make_marschner_lobb({33, 31, 29});
  for (const bool uneven : {false, true}) {
    const sl::Box box = grid_box(v.dims, blocks_for(world_size()), world_rank(), uneven);
    const std::vector<float> voxels = brick_voxels(v, box, 0);
    sl::Renderer grid(MPI_COMM_WORLD, source_of(v, box, voxels, 0), settings());
    sl::Renderer kd(MPI_COMM_WORLD, sl::VolumeSource{"marschner-lobb:33x31x29", ""}, settings());
    for (const sl::View view : {sl::View{}, sl::View{35, 20, 1, false}, sl::View{120, 30, 1, true}}) {
      const sl::RenderedFrame a = grid.render(view);
      const std::vector<float> mine(a.pixels.begin(), a.pixels.end());
      const sl::RenderedFrame b = kd.render(view);
      if (world_rank() == 0) {
        ASSERT_EQ(mine.size(), b.pixels.size());
        double worst = 0;
        for (std::size_t i = 0; i < mine.size(); ++i)
          worst = std::max(worst, static_cast<double>(std::fabs(mine[i] - b.pixels[i])));
        EXPECT_LE(worst, 1.0 / 255) << "azimuth " << view.azimuth << (uneven ? ", uneven" : "");
      }
    }
  }
}

TEST(Renderer, GhostLayersGivenEqualGhostLayersExchanged) {
  const Volume v = test_volume();
  const sl::Box box = grid_box(v.dims, blocks_for(world_size()), world_rank(), true);
  const std::vector<float> bare = brick_voxels(v, box, 0), ghosted = brick_voxels(v, box, 1);
  sl::Renderer without(MPI_COMM_WORLD, source_of(v, box, bare, 0), settings());
  sl::Renderer with(MPI_COMM_WORLD, source_of(v, box, ghosted, 1), settings());
  const sl::View view{30, 25, 1.2, false};
  const sl::RenderedFrame a = without.render(view);
  const std::vector<float> first(a.pixels.begin(), a.pixels.end());
  const sl::RenderedFrame b = with.render(view);
  EXPECT_EQ(first, std::vector<float>(b.pixels.begin(), b.pixels.end()));
}

TEST(Renderer, UpdateReadsTheVoxelsAgain) {
  const Volume v = test_volume();
  Volume other = make_sphere({33, 31, 29});
  other.spacing = v.spacing;
  const sl::Box box = grid_box(v.dims, blocks_for(world_size()), world_rank(), false);
  std::vector<float> voxels = brick_voxels(other, box, 0);
  sl::Renderer renderer(MPI_COMM_WORLD, source_of(v, box, voxels, 0), settings());
  (void)renderer.render();
  voxels = brick_voxels(v, box, 0);  // the same size, so the same place
  renderer.update(voxels.data());
  const sl::RenderedFrame frame = renderer.render();
  if (world_rank() == 0) {
    EXPECT_LE(difference_from_reference(frame, v, {}), 1.0 / 255);
  }
}

TEST(Renderer, NamedVolumeMatchesTheWholeVolume) {
  sl::RenderSettings s = settings();
  sl::Renderer renderer(MPI_COMM_WORLD, sl::VolumeSource{"marschner-lobb:33x31x29", ""}, s);
  const sl::RenderedFrame frame = renderer.render({40, 10, 1, false});
  Volume v = make_marschner_lobb({33, 31, 29});
  if (world_rank() == 0) {
    EXPECT_LE(difference_from_reference(frame, v, {40, 10, 1, false}), 1.0 / 255);
  }
}

TEST(Renderer, BricksCutForTheRaysMatchTheWholeVolume) {
  // Cut for an orbit about z: the image is the whole volume's from every side.
  Volume v = make_marschner_lobb({33, 31, 29});
  sl::VolumeSource source{"marschner-lobb:33x31x29", "", {1, 1, 0.5}};
  sl::Renderer renderer(MPI_COMM_WORLD, source, settings());
  for (const sl::View view : {sl::View{0, 0, 1, false}, sl::View{90, 20, 1, false}, sl::View{200, -30, 1.3, true}}) {
    const sl::RenderedFrame frame = renderer.render(view);
    if (world_rank() == 0) {
      EXPECT_LE(difference_from_reference(frame, v, view), 1.0 / 255) << view.azimuth;
    }
  }
  // Values outside [0, 1], on one rank: one error on every rank.
  source.rays_along = {1, world_rank() == world_size() - 1 ? 2.0 : 1.0, 0};
  try {
    sl::Renderer bad(MPI_COMM_WORLD, source, settings());
    ADD_FAILURE() << "rank " << world_rank() << ": rays_along of 2 accepted";
  } catch (const sl::Error& e) {
    EXPECT_NE(std::string(e.what()).find("rays_along"), std::string::npos) << e.what();
  }
}

TEST(Renderer, WritePngWritesTheFrameAsTheCommandDoes) {
  sl::Renderer renderer(MPI_COMM_WORLD, sl::VolumeSource{"marschner-lobb:33x31x29", ""}, settings());
  const sl::RenderedFrame frame = renderer.render({40, 10, 1, false});
  const std::filesystem::path folder = std::filesystem::temp_directory_path() /
                                       ("sortlast_write_png_" + std::to_string(::getpid()));
  std::filesystem::create_directories(folder);
  if (world_rank() == 0) {
    const std::filesystem::path path = folder / "frame.png";
    sl::write_png(path.string(), frame);
    const PngImage png = read_png(path);
    ASSERT_EQ(png.width, frame.width);
    ASSERT_EQ(png.height, frame.height);
    ASSERT_EQ(png.channels, 3);
    // Over black, clamped, rounded: each byte is its premultiplied channel times 255.
    int worst = 0, lit = 0;
    for (std::int64_t i = 0; i < frame.width * frame.height; ++i)
      for (int c = 0; c < 3; ++c) {
        const float v = std::clamp(frame.pixels[static_cast<std::size_t>(i * 4 + c)], 0.0f, 1.0f) * 255.0f;
        const int byte = png.pixels[static_cast<std::size_t>(i * 3 + c)];
        worst = std::max(worst, static_cast<int>(std::ceil(std::abs(v - static_cast<float>(byte)))));
        lit += byte > 0 ? 1 : 0;
      }
    EXPECT_LE(worst, 1);
    EXPECT_GT(lit, 100) << "the frame shows the volume";
    // A file that cannot be written: an Error naming it, and no file.
    const std::string bad = (folder / "no-such-folder" / "frame.png").string();
    try {
      sl::write_png(bad, frame);
      ADD_FAILURE() << "writing into a missing folder did not throw";
    } catch (const sl::Error& e) {
      EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
    }
    EXPECT_FALSE(std::filesystem::exists(bad));
  } else {
    // Not the root: no image to write.
    EXPECT_THROW(sl::write_png((folder / "other.png").string(), frame), sl::Error);
  }
  // Kept distributed: a piece is not an image.
  const sl::RenderedFrame piece = renderer.render({40, 10, 1, false}, {0, true});
  if (world_size() > 1) {
    EXPECT_THROW(sl::write_png((folder / "piece.png").string(), piece), sl::Error);
  }
  MPI_Barrier(MPI_COMM_WORLD);
  if (world_rank() == 0) std::filesystem::remove_all(folder);
  MPI_Barrier(MPI_COMM_WORLD);
}

TEST(Renderer, RanksWithoutABrickTakePartQuietly) {
  // Every brick on the ranks of even number; the others hold nothing.
  const int p = world_size(), holders = (p + 1) / 2;
  const Volume v = test_volume();
  sl::Box box;
  if (world_rank() % 2 == 0) box = grid_box(v.dims, {1, 1, holders}, world_rank() / 2, false);
  const std::vector<float> voxels = brick_voxels(v, box, 0);
  sl::Renderer renderer(MPI_COMM_WORLD, source_of(v, box, voxels, 0), settings());
  const sl::RenderedFrame frame = renderer.render({60, 15, 1, false});
  EXPECT_EQ(renderer.stats().rank_rendered, world_rank() % 2 == 0);
  if (world_rank() == 0) {
    EXPECT_LE(difference_from_reference(frame, v, {60, 15, 1, false}), 1.0 / 255);
  }
}

// The volume with 0 (transparent in "mri") in every voxel the odd ranks' renderers read: their
// blocks, one layer below and two above.
Volume with_odd_blocks_cleared(const Volume& v, const std::array<int, 3>& blocks) {
  Volume out = v;
  for (int r = 1; r < world_size(); r += 2) {
    const sl::Box b = grid_box(v.dims, blocks, r, false);
    std::int64_t lo[3], hi[3];
    for (std::size_t a = 0; a < 3; ++a) {
      lo[a] = std::max<std::int64_t>(0, b.lo[a] - 1);
      hi[a] = std::min<std::int64_t>(v.dims[a], b.hi[a] + 2);
    }
    for (std::int64_t z = lo[2]; z < hi[2]; ++z)
      for (std::int64_t y = lo[1]; y < hi[1]; ++y)
        for (std::int64_t x = lo[0]; x < hi[0]; ++x) out.voxels[static_cast<std::size_t>(out.index(x, y, z))] = 0;
  }
  update_value_range(out);
  return out;
}

TEST(Renderer, RanksWithNothingToShowSitCompositingOut) {
  // Frames over the whole field, then with the odd ranks' blocks transparent, then whole again:
  // the set of ranks compositing changes twice, and every frame equals the single-brick image.
  const Volume whole = test_volume();
  const std::array<int, 3> blocks = blocks_for(world_size());
  const Volume cleared = with_odd_blocks_cleared(whole, blocks);
  const sl::Box box = grid_box(whole.dims, blocks, world_rank(), false);
  std::vector<float> voxels = brick_voxels(whole, box, 0);
  sl::Renderer renderer(MPI_COMM_WORLD, source_of(whole, box, voxels, 0), settings());
  const sl::View view{50, 20, 1, false};
  for (const Volume* v : {&whole, &cleared, &whole, &cleared}) {
    voxels = brick_voxels(*v, box, 0);
    renderer.update(voxels.data());
    const sl::RenderedFrame frame = renderer.render(view, {world_size() - 1, false});
    // The even ranks and the root.
    const int p = world_size(), expected = v == &whole ? p : (p + 1) / 2 + (p - 1) % 2;
    if (world_rank() == world_size() - 1) {
      // The frame's root composites even when its own block is blank.
      EXPECT_LE(difference_from_reference(frame, *v, view), 1.0 / 255);
    } else {
      EXPECT_TRUE(frame.pixels.empty());
    }
    EXPECT_EQ(renderer.stats().ranks_compositing, expected);
  }
}

// Making a renderer over `box` (and `type`, `voxels`) fails on every rank with a message
// containing `expected`.
void expect_refused(const sl::Box& box, const std::string& expected, sl::VoxelType type = sl::VoxelType::float32,
                    bool null_voxels = false) {
  const Volume v = test_volume();
  const std::vector<float> voxels(static_cast<std::size_t>(v.voxel_count()));
  sl::BrickSource src = source_of(v, box, voxels, 0);
  src.type = type;
  if (null_voxels) src.voxels = nullptr;
  try {
    sl::Renderer renderer(MPI_COMM_WORLD, src, settings());
    ADD_FAILURE() << "rank " << world_rank() << ": no error, expected one containing '" << expected << "'";
  } catch (const sl::Error& e) {
    EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << "rank " << world_rank() << ": " << e.what();
  }
}

TEST(Renderer, RefusesBadLayoutsOnEveryRank) {
  const Volume v = test_volume();
  const int rank = world_rank(), p = world_size();
  const sl::Box mine = grid_box(v.dims, {1, 1, p}, rank, false);
  sl::Box grown = mine;
  if (rank == 0) grown.hi[2] += 1;
  if (p > 1) expect_refused(grown, "overlap");
  sl::Box shrunk = mine;
  if (rank == p - 1) shrunk.hi[2] -= 1;
  expect_refused(shrunk, "leave a hole");
  sl::Box outside = mine;
  if (rank == p - 1) outside.hi[2] += 2;
  expect_refused(outside, "outside the volume");
  expect_refused(mine, "null pointer", sl::VoxelType::float32, rank == p - 1);
  expect_refused(mine, "unknown voxel type", rank == 0 ? static_cast<sl::VoxelType>(17) : sl::VoxelType::float32);
  if (p > 1) expect_refused(mine, "int16 voxels, rank 0 float32", rank == 1 ? sl::VoxelType::int16 : sl::VoxelType::float32);
}

// The histogram of every voxel of `v`, binned as Renderer::histogram bins them.
std::vector<std::int64_t> whole_volume_histogram(const Volume& v, int bins) {
  float lo = v.voxels[0], hi = v.voxels[0];
  for (const float x : v.voxels) lo = std::min(lo, x), hi = std::max(hi, x);
  std::vector<std::int64_t> counts(static_cast<std::size_t>(bins), 0);
  const double scale = hi > lo ? bins / (static_cast<double>(hi) - lo) : 0;
  for (const float x : v.voxels) {
    const double at = std::floor((x - static_cast<double>(lo)) * scale);
    ++counts[static_cast<std::size_t>(std::clamp(at, 0.0, bins - 1.0))];
  }
  return counts;
}

TEST(Renderer, HistogramCountsEveryVoxelOnce) {
  // The k-d bricks of a named volume and the caller's uneven grid alike.
  const Volume v = make_marschner_lobb({33, 31, 29});
  const std::vector<std::int64_t> expected = whole_volume_histogram(v, 64);
  sl::Renderer kd(MPI_COMM_WORLD, sl::VolumeSource{"marschner-lobb:33x31x29", ""}, settings());
  const sl::Box box = grid_box(v.dims, blocks_for(world_size()), world_rank(), true);
  const std::vector<float> voxels = brick_voxels(v, box, 0);
  sl::Renderer grid(MPI_COMM_WORLD, source_of(v, box, voxels, 0), settings());
  for (sl::Renderer* r : {&kd, &grid}) {
    const sl::ValueHistogram h = r->histogram(64);
    EXPECT_EQ(h.counts, expected);
    EXPECT_FLOAT_EQ(static_cast<float>(h.min), *std::min_element(v.voxels.begin(), v.voxels.end()));
    EXPECT_FLOAT_EQ(static_cast<float>(h.max), *std::max_element(v.voxels.begin(), v.voxels.end()));
  }
  std::int64_t total = 0;
  for (const std::int64_t c : expected) total += c;
  EXPECT_EQ(total, v.dims[0] * v.dims[1] * v.dims[2]);
  EXPECT_THROW((void)kd.histogram(0), sl::Error);
}

TEST(Renderer, RefusesBadSettingsOnEveryRank) {
  const Volume v = test_volume();
  const sl::Box box = grid_box(v.dims, {1, 1, world_size()}, world_rank(), false);
  const std::vector<float> voxels = brick_voxels(v, box, 0);
  sl::RenderSettings s = settings();
  s.method = "no-such-method";
  EXPECT_THROW(sl::Renderer(MPI_COMM_WORLD, source_of(v, box, voxels, 0), s), sl::Error);
  s = settings();
  s.transfer = "no-such-preset";
  EXPECT_THROW(sl::Renderer(MPI_COMM_WORLD, source_of(v, box, voxels, 0), s), sl::Error);
  s = settings();
  s.transfer_points = {{0.5, 1, 1, 1, 0.1}, {0.2, 1, 1, 1, 0.5}};  // not increasing
  EXPECT_THROW(sl::Renderer(MPI_COMM_WORLD, source_of(v, box, voxels, 0), s), sl::Error);
}

// Whether every rank holds the same `text`.
bool same_everywhere(const std::string& text) {
  const long long h = static_cast<long long>(std::hash<std::string>{}(text) >> 1);
  long long low = h, high = h;
  MPI_Allreduce(MPI_IN_PLACE, &low, 1, MPI_LONG_LONG, MPI_MIN, MPI_COMM_WORLD);
  MPI_Allreduce(MPI_IN_PLACE, &high, 1, MPI_LONG_LONG, MPI_MAX, MPI_COMM_WORLD);
  return low == high;
}

// The message `call` throws as sl::Error ("" when it throws nothing), checked to be the same on
// every rank.
template <class F>
std::string error_of(F&& call) {
  std::string message;
  try {
    call();
  } catch (const sl::Error& e) {
    message = e.what();
  }
  EXPECT_TRUE(same_everywhere(message)) << "rank " << world_rank() << ": " << message;
  return message;
}

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

// A renderer over this rank's block of the test volume (the grid of blocks_for).
struct GridRenderer {
  Volume v = test_volume();
  sl::Box box = grid_box(v.dims, blocks_for(world_size()), world_rank(), false);
  std::vector<float> voxels = brick_voxels(v, box, 0);
  sl::Renderer renderer{MPI_COMM_WORLD, source_of(v, box, voxels, 0), settings()};
};

TEST(RendererSettings, SetSizeRendersAtTheNewSize) {
  GridRenderer g;
  const sl::View view{35, 20, 1, false};
  for (const auto& [w, h] : {std::pair<std::int64_t, std::int64_t>{32, 28}, {64, 56}, {80, 41}, {80, 41}, {64, 56}}) {
    g.renderer.set_size(w, h);
    EXPECT_EQ(g.renderer.width(), w);
    EXPECT_EQ(g.renderer.height(), h);
    EXPECT_EQ(g.renderer.settings().width, w);
    const sl::RenderedFrame frame = g.renderer.render(view);
    EXPECT_EQ(frame.width, w);
    EXPECT_EQ(frame.height, h);
    if (world_rank() == 0) {
      EXPECT_LE(difference_from_reference(frame, g.v, view, w, h), 1.0 / 255) << w << "x" << h;
    } else {
      EXPECT_TRUE(frame.pixels.empty());
    }
  }
}

TEST(RendererSettings, SetSizeRefusesBadSizesOnEveryRank) {
  GridRenderer g;
  EXPECT_TRUE(contains(error_of([&] { g.renderer.set_size(0, 40); }), "image size 0x40 is not in 1..16384"));
  EXPECT_TRUE(contains(error_of([&] { g.renderer.set_size(30, -2); }), "image size 30x-2"));
  EXPECT_TRUE(contains(error_of([&] { g.renderer.set_size(20000, 30); }), "image size 20000x30"));
  // One rank alone passing a bad size: every rank gets its message.
  const std::string one = error_of([&] { g.renderer.set_size(world_rank() == world_size() - 1 ? 0 : 32, 32); });
  EXPECT_TRUE(contains(one, "image size 0x32")) << one;
  if (world_size() > 1) {
    const std::string differ = error_of([&] { g.renderer.set_size(world_rank() == 0 ? 33 : 32, 32); });
    EXPECT_TRUE(contains(differ, "ranks disagree on the image width")) << differ;
  }
  // A refusal on one rank while the others set a good size.
  const std::string refused = error_of([&] {
    if (world_rank() == 0) g.renderer.refuse_settings("rank 0 cannot read its size");
    g.renderer.set_size(32, 32);
  });
  EXPECT_TRUE(contains(refused, "rank 0 cannot read its size")) << refused;
  // The renderer kept its size and still renders.
  EXPECT_EQ(g.renderer.width(), 64);
  EXPECT_EQ(g.renderer.height(), 56);
  const sl::RenderedFrame frame = g.renderer.render();
  if (world_rank() == 0) {
    EXPECT_LE(difference_from_reference(frame, g.v, {}), 1.0 / 255);
  }
}

TEST(RendererSettings, SetMethodCompositesWithEachMethod) {
  GridRenderer g;
  const sl::View view{120, 30, 1, true};
  for (const std::string method : {"bs", "bslc", "bsbr", "radixk", "direct-rle", "bsi-brc", "serial", "bsbrc"}) {
    g.renderer.set_method(method);
    EXPECT_EQ(g.renderer.settings().method, method);
    EXPECT_EQ(g.renderer.options().method, method);
    const sl::RenderedFrame frame = g.renderer.render(view);
    if (world_rank() == 0) {
      EXPECT_LE(difference_from_reference(frame, g.v, view), 1.0 / 255) << method;
    }
  }
}

TEST(RendererSettings, BadMethodIsRefusedOnEveryRank) {
  GridRenderer g;
  const std::string bad = error_of([&] { g.renderer.set_method("no-such-method"); });
  EXPECT_TRUE(contains(bad, "unknown method 'no-such-method'")) << bad;
  const std::string one = error_of([&] { g.renderer.set_method(world_rank() == 0 ? "bs-nothing" : "bs"); });
  EXPECT_TRUE(contains(one, "bs-nothing")) << one;
  if (world_size() > 1) {
    const std::string differ = error_of([&] { g.renderer.set_method(world_rank() == 0 ? "bs" : "bsbr"); });
    EXPECT_TRUE(contains(differ, "ranks disagree on the settings")) << differ;
  }
  EXPECT_EQ(g.renderer.settings().method, "radixk-auto");  // the default, kept
  const sl::RenderedFrame frame = g.renderer.render();
  if (world_rank() == 0) {
    EXPECT_LE(difference_from_reference(frame, g.v, {}), 1.0 / 255);
  }
}

TEST(RendererSettings, SetOptionsTakesEveryCompositingOption) {
  GridRenderer g;
  const sl::View view{50, 10, 1, false};
  const Image<RGBA32> reference = reference_image(g.v, view);
  // An opaque black background: opacity 1 everywhere, the colours unchanged (premultiplied).
  sl::Options o;
  o.method = "bs";
  o.background = {0, 0, 0, 1};
  o.remainder = "fold";
  o.wire = "half";
  g.renderer.set_options(o);
  EXPECT_EQ(g.renderer.options().background, o.background);
  EXPECT_EQ(g.renderer.options().wire, "half");
  for (const bool distributed : {false, true}) {
    const sl::RenderedFrame frame = g.renderer.render(view, {0, distributed});
    if (world_rank() != 0 && !distributed) {
      EXPECT_TRUE(frame.pixels.empty());
      continue;
    }
    ASSERT_EQ(frame.pixels.size(), static_cast<std::size_t>(64 * 56 * 4));
    double worst = 0;
    bool opaque = true;
    const sl::Region& r = frame.region;
    for (std::int64_t y = r.y0; y < r.y1; ++y)
      for (std::int64_t x = r.x0; x < r.x1; ++x) {
        const std::int64_t i = y * 64 + x;
        if (((i - r.phase) % r.stride + r.stride) % r.stride != 0) continue;
        for (int c = 0; c < 3; ++c)
          worst = std::max(worst, static_cast<double>(std::fabs(frame.pixels[static_cast<std::size_t>(i * 4 + c)] -
                                                                reference.data()[i].c[c])));
        opaque = opaque && std::fabs(frame.pixels[static_cast<std::size_t>(i * 4 + 3)] - 1.0f) <= 1e-6f;
      }
    EXPECT_LE(worst, 2.0 / 255) << (distributed ? "distributed" : "gathered");  // half floats on the wire
    EXPECT_TRUE(opaque);
  }
  // A radix that fits the ranks, then one for a method that takes none, then one that does not fit.
  o = sl::Options{};
  o.method = "radixk";
  if (world_size() > 1) {
    o.radix = {world_size()};
    g.renderer.set_options(o);
    const sl::RenderedFrame frame = g.renderer.render(view);
    if (world_rank() == 0) {
      EXPECT_LE(difference_from_reference(frame, g.v, view), 1.0 / 255);
    }
    EXPECT_TRUE(contains(error_of([&] { g.renderer.set_method("bsbrc"); }), "a radix is for the radixk methods"));
    o.radix = {world_size() + 1};
    EXPECT_FALSE(error_of([&] { g.renderer.set_options(o); }).empty());
  } else {
    g.renderer.set_options(o);
  }
  o = sl::Options{};
  o.background = {0, 0, 1};
  EXPECT_TRUE(contains(error_of([&] { g.renderer.set_options(o); }), "background has 3 values"));
  o.background = {0, 0, 0, 2};
  EXPECT_TRUE(contains(error_of([&] { g.renderer.set_options(o); }), "background takes values in 0..1, not 2"));
  o = sl::Options{};
  o.wire = "morse";
  EXPECT_TRUE(contains(error_of([&] { g.renderer.set_options(o); }), "wire must be native, half or rgba8, not 'morse'"));
  o = sl::Options{};
  o.remainder = "drop";
  EXPECT_TRUE(contains(error_of([&] { g.renderer.set_options(o); }), "drop"));
  EXPECT_EQ(g.renderer.options().method, "radixk");  // the last good options stay
}

TEST(RendererSettings, SetThreadsKeepsTheImage) {
  GridRenderer g;
  const sl::View view{200, -40, 1.3, false};
  const sl::RenderedFrame one = g.renderer.render(view);
  const std::vector<float> first(one.pixels.begin(), one.pixels.end());
  g.renderer.set_threads(world_rank() % 2 == 0 ? 3 : 2);  // the ranks may differ
  EXPECT_EQ(g.renderer.threads(), world_rank() % 2 == 0 ? 3 : 2);
  const sl::RenderedFrame two = g.renderer.render(view);
  EXPECT_EQ(first, std::vector<float>(two.pixels.begin(), two.pixels.end()));
  g.renderer.set_threads(0);
  EXPECT_GE(g.renderer.threads(), 1);
  EXPECT_EQ(g.renderer.settings().threads, 0);
  const std::string bad = error_of([&] { g.renderer.set_threads(world_rank() == 0 ? -1 : 1); });
  EXPECT_TRUE(contains(bad, "threads must be in 0..1024 (0: the rank's share of its node), not -1")) << bad;
  EXPECT_TRUE(contains(error_of([&] { g.renderer.set_threads(5000); }), "threads must be in 0..1024"));
  EXPECT_EQ(g.renderer.settings().threads, 0);
}

TEST(RendererSettings, SettingsSurviveTransferChanges) {
  GridRenderer g;
  g.renderer.set_size(40, 30);
  g.renderer.set_method("bs");
  g.renderer.set_transfer("ct-bone");
  EXPECT_EQ(g.renderer.settings().transfer, "ct-bone");
  g.renderer.set_transfer("mri");
  g.renderer.set_threads(2);  // keeps the transfer function
  EXPECT_EQ(g.renderer.settings().transfer, "mri");
  EXPECT_EQ(g.renderer.settings().method, "bs");
  const sl::RenderedFrame frame = g.renderer.render();
  if (world_rank() == 0) {
    EXPECT_LE(difference_from_reference(frame, g.v, {}, 40, 30), 1.0 / 255);
  }
}

}  // namespace
}  // namespace sortlast
