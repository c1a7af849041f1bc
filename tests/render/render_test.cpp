// The ray caster: the integrator against an analytic case, the same image for any number of
// bricks (no seams), visibility order from all 26 directions, cameras and transfer functions.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "render_helpers.hpp"
#include "sortlast/render/camera.hpp"
#include "sortlast/render/raycast.hpp"
#include "sortlast/render/transfer_function.hpp"
#include "sortlast/volume/synthetic.hpp"

namespace sortlast {
namespace {

using test::max_difference;
using test::render_in_bricks;

TransferFunction constant_tf(double opacity, double unit) {
  return parse_transfer_function(R"({"opacity": [[0, )" + std::to_string(opacity) +
                                     R"(]], "color": [[0, 0.2, 0.6, 1.0]], "opacity_unit": )" + std::to_string(unit) + "}",
                                 "test");
}

// A box of constant density seen face on: opacity 1 - exp(-sigma L), colour premultiplied.
TEST(Integrator, ConstantBoxMatchesBeerLambert) {
  for (const Vec3d spacing : {Vec3d{1, 1, 1}, Vec3d{2, 1, 0.5}}) {
    for (double step : {0.5, 0.37, 1.0}) {
      Volume v = make_constant({17, 12, 9}, 1.0f);
      v.spacing = spacing;
      const double alpha = 0.05, unit = 1.0;
      const double sigma = -std::log(1 - alpha) / unit;
      const TransferFunction tf = constant_tf(alpha, unit);
      const double length = 16 * spacing[0];  // domain [0, n-1] along x, world units
      const Camera cam = orthographic_camera({0, 0, 0}, {1, 0, 0}, {0, 0, 1}, 2.0, 1000, 9, 9);
      RenderOptions options;
      options.step = step;
      options.termination = 1.0f;
      const Image<RGBA32> img = render_volume(v, tf, cam, options);
      const double expected = 1 - std::exp(-sigma * length);
      for (std::int64_t y = 0; y < 9; ++y)
        for (std::int64_t x = 0; x < 9; ++x) {
          const RGBA32 p = img.at(x, y);
          EXPECT_NEAR(p.c[3], expected, 1e-3) << "step " << step << " spacing " << spacing[0];
          EXPECT_NEAR(p.c[1], 0.6 * expected, 1e-3);
        }
      // Split into bricks along the ray, the composite is the same.
      const Image<RGBA32> split = render_in_bricks(v, 4, tf, cam, false, options);
      EXPECT_LE(max_difference(img, split), 1e-5);
    }
  }
}

TEST(Integrator, DiagonalRayThroughBox) {
  Volume v = make_constant({21, 21, 21}, 1.0f);
  const double alpha = 0.02;
  const TransferFunction tf = constant_tf(alpha, 1.0);
  // The central ray along (1, 1, 1) crosses the whole diagonal: L = 20 sqrt(3).
  const Camera cam = orthographic_camera({0, 0, 0}, {1, 1, 1}, {0, 0, 1}, 0.5, 1000, 1, 1);
  RenderOptions options;
  options.termination = 1.0f;
  const Image<RGBA32> img = render_volume(v, tf, cam, options);
  EXPECT_NEAR(img.at(0, 0).c[3], 1 - std::exp(std::log(1 - alpha) * 20 * std::sqrt(3.0)), 1e-3);
}

// NaN voxels (how the readers store every non-finite voxel) are transparent: a volume of NaN
// renders blank, and NaN beside finite voxels, shaded, leaves every pixel finite and lets
// more light through than the finite volume.
TEST(Integrator, NonFiniteVoxelsAreTransparent) {
  const TransferFunction tf = parse_transfer_function(
      R"({"opacity": [[0, 0.3], [1, 0.3]], "color": [[0, 1, 1, 1]], "shading": {"ambient": 0.3, "diffuse": 0.7}})", "test");
  Volume v = make_sphere({15, 15, 15});
  const Camera cam = make_camera({}, VolumeFrame{v.dims, v.spacing}, 24, 24);
  const Image<RGBA32> finite = render_volume(v, tf, cam);
  for (std::size_t i = 0; i < v.voxels.size(); i += 3) v.voxels[i] = std::numeric_limits<float>::quiet_NaN();
  v.voxels[7] = std::numeric_limits<float>::infinity();
  update_value_range(v);
  EXPECT_EQ(v.infinite_voxels, 1);
  EXPECT_GT(v.nan_voxels, 1000);
  const Image<RGBA32> holes = render_volume(v, tf, cam);
  double sum_finite = 0, sum_holes = 0;
  for (std::int64_t y = 0; y < 24; ++y)
    for (std::int64_t x = 0; x < 24; ++x) {
      for (const float c : holes.at(x, y).c) ASSERT_TRUE(std::isfinite(c)) << x << " " << y;
      sum_finite += finite.at(x, y).c[3];
      sum_holes += holes.at(x, y).c[3];
    }
  EXPECT_GT(sum_finite, 0);
  EXPECT_LT(sum_holes, 0.5 * sum_finite);
  std::fill(v.voxels.begin(), v.voxels.end(), std::numeric_limits<float>::quiet_NaN());
  update_value_range(v);
  EXPECT_EQ(count_nonblank(render_volume(v, tf, cam)), 0);
}

TEST(Integrator, EmptyTransferGivesBlankImage) {
  const Volume v = make_sphere({16, 16, 16});
  const TransferFunction tf = parse_transfer_function(R"({"opacity": [[0, 0], [1, 0]]})", "zero");
  const Camera cam = make_camera({}, VolumeFrame{v.dims, v.spacing}, 16, 16);
  EXPECT_EQ(count_nonblank(render_volume(v, tf, cam)), 0);
}

// The composite of P bricks equals the single-brick image for many P and views, shaded and
// perspective included: samples lie on one lattice and each belongs to one brick.
TEST(Bricks, SameImageForAnyNumberOfBricks) {
  Volume v = make_marschner_lobb({33, 29, 25});
  v.spacing = {1.0, 1.2, 0.9};
  const TransferFunction tf = parse_transfer_function(transfer_function_text("cube"), "cube");
  const VolumeFrame frame{v.dims, v.spacing};
  const std::vector<ViewSpec> views = {{0, 0, 1, false}, {30, 20, 1.3, false}, {-135, -50, 1, false},
                                       {90, 0, 1, false}, {45, 35, 1.5, true}, {200, 70, 1, true}};
  for (const ViewSpec& view : views) {
    const Camera cam = make_camera(view, frame, 48, 40);
    const Image<RGBA32> one = render_volume(v, tf, cam);
    ASSERT_GT(count_nonblank(one), 100);
    for (int count : {2, 3, 4, 5, 8, 16}) {
      const Image<RGBA32> many = render_in_bricks(v, count, tf, cam);
      EXPECT_LE(max_difference(one, many), 1.0 / 255) << count << " bricks, azimuth " << view.azimuth;
    }
  }
}

// A volume whose k-d bricks have different values, hence colours, half transparent.
struct ColouredBricks {
  Volume volume;
  TransferFunction tf;
};

ColouredBricks coloured_bricks(int count) {
  ColouredBricks c;
  c.volume = make_constant({25, 25, 25}, 0.0f);
  const KdTree tree = KdTree::build(c.volume.dims, count);
  for (std::int64_t z = 0; z < 25; ++z)
    for (std::int64_t y = 0; y < 25; ++y)
      for (std::int64_t x = 0; x < 25; ++x) {
        const std::int64_t p[3] = {std::min<std::int64_t>(x, 23), std::min<std::int64_t>(y, 23), std::min<std::int64_t>(z, 23)};
        for (int b = 0; b < count; ++b) {
          const Box3& box = tree.brick(b);
          if (p[0] >= box.lo[0] && p[0] < box.hi[0] && p[1] >= box.lo[1] && p[1] < box.hi[1] && p[2] >= box.lo[2] &&
              p[2] < box.hi[2])
            c.volume.voxels[static_cast<std::size_t>(c.volume.index(x, y, z))] = static_cast<float>(b + 1);
        }
      }
  update_value_range(c.volume);
  std::string colours, opacity;
  const double palette[8][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 1, 0}, {1, 0, 1}, {0, 1, 1}, {1, 0.5, 0}, {0.5, 0, 1}};
  for (int b = 0; b < count; ++b) {
    const auto& p = palette[b % 8];
    colours += (b ? "," : "") + std::string("[") + std::to_string(b + 1) + "," + std::to_string(p[0]) + "," +
               std::to_string(p[1]) + "," + std::to_string(p[2]) + "]";
  }
  c.tf = parse_transfer_function(R"({"opacity": [[0, 0], [0.5, 0], [1, 0.12]], "color": [)" + colours + "]}", "bricks");
  return c;
}

TEST(VisibilityOrder, AllTwentySixDirections) {
  for (int count : {8, 6}) {
    const ColouredBricks cb = coloured_bricks(count);
    const VolumeFrame frame{cb.volume.dims, cb.volume.spacing};
    int directions = 0;
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          if (dx == 0 && dy == 0 && dz == 0) continue;
          ++directions;
          const Vec3d dir{double(dx), double(dy), double(dz)};
          const double r = frame.radius();
          for (bool perspective : {false, true}) {
            const Camera cam = perspective
                                   ? perspective_camera(-1.6 * r * normalize(dir), {0, 0, 0}, {0, 0, 1}, 80, 40, 40)
                                   : orthographic_camera({0, 0, 0}, dir, {0, 0, 1}, r, 3 * r, 40, 40);
            const Image<RGBA32> one = render_volume(cb.volume, cb.tf, cam);
            const Image<RGBA32> right = render_in_bricks(cb.volume, count, cb.tf, cam);
            const Image<RGBA32> reversed = render_in_bricks(cb.volume, count, cb.tf, cam, true);
            EXPECT_LE(max_difference(one, right), 1.0 / 255)
                << count << " bricks, direction " << dx << dy << dz << (perspective ? " perspective" : "");
            EXPECT_GT(max_difference(one, reversed), 0.1)
                << "reversing the order must change the image: direction " << dx << dy << dz;
          }
        }
    EXPECT_EQ(directions, 26);
  }
}

TEST(Camera, DefaultViewFitsTheVolume) {
  const VolumeFrame frame{{65, 65, 33}, {1, 1, 2}};
  const Camera cam = make_camera({}, frame, 100, 100);
  // The volume's corners project inside the image.
  for (int corner = 0; corner < 8; ++corner) {
    Vec3d v{};
    for (int a = 0; a < 3; ++a) v[a] = (corner >> a & 1) ? static_cast<double>(frame.dims[a] - 1) : 0.0;
    double px, py;
    ASSERT_TRUE(cam.project(frame.to_world(v), px, py));
    EXPECT_GE(px, 0);
    EXPECT_LE(px, 100);
    EXPECT_GE(py, 0);
    EXPECT_LE(py, 100);
  }
  // Azimuth 0 looks along -y with +z up; elevation 90 looks down.
  EXPECT_NEAR(cam.forward[1], -1, 1e-12);
  EXPECT_NEAR(cam.up[2], 1, 1e-12);
  EXPECT_NEAR(make_camera({0, 90, 1, false}, frame, 10, 10).forward[2], -1, 1e-12);
  const Camera p = make_camera({90, 0, 2, true}, frame, 10, 10);
  EXPECT_TRUE(p.perspective);
  EXPECT_GT(p.position[0], frame.radius());  // outside the volume, on the +x side
  // A pixel's ray projects back onto that pixel.
  Vec3d o, d;
  p.ray(3, 7, o, d);
  double px, py;
  ASSERT_TRUE(p.project(o + 50.0 * d, px, py));
  EXPECT_NEAR(px, 3.5, 1e-9);
  EXPECT_NEAR(py, 7.5, 1e-9);
}

TEST(TransferFunction, PresetsParseAndInterpolate) {
  for (const std::string& name : transfer_presets()) EXPECT_NO_THROW(parse_transfer_function(transfer_function_text(name), name));
  EXPECT_EQ(transfer_presets().size(), 4u);
  const TransferFunction tf = parse_transfer_function(
      R"({"domain": "normalized", "opacity": [[0.2, 0], [0.6, 0.8]], "intensity": [[0, 0.5]]})", "t");
  EXPECT_NEAR(tf.evaluate(40, 0, 100)[3], 0.4, 1e-12);  // halfway between 0.2 and 0.6
  EXPECT_NEAR(tf.evaluate(100, 0, 100)[3], 0.8, 1e-12);
  EXPECT_EQ(tf.evaluate(0, 0, 100)[0], 0.5);
  EXPECT_FALSE(tf.shading.enabled);
}

TEST(TransferFunction, Errors) {
  const auto expect_error = [](const std::string& json, const std::string& part) {
    try {
      parse_transfer_function(json, "f.json");
      FAIL() << "accepted " << json;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
      EXPECT_EQ(std::string(e.what()).rfind("f.json", 0), 0u) << e.what();
    }
  };
  expect_error("{", "not valid JSON");
  expect_error("3", "JSON object");  // an array is a file of ParaView presets (paraview_preset_test)
  expect_error(R"({"color": [[0, 1, 1, 1]]})", "missing \"opacity\"");
  expect_error(R"({"opacity": [[1, 0], [0, 1]]})", "increase");
  expect_error(R"({"opacity": [[0, 1.5]]})", "outside [0, 1]");
  expect_error(R"({"opacity": [[0, "x"]]})", "must be a number");
  expect_error(R"({"opacity": [[0, 1]], "colour": []})", "unknown key");
  expect_error(R"({"opacity": [[0, 1]], "domain": "log"})", "domain");
  try {
    transfer_function_text("ct-nothing");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("unknown preset"), std::string::npos);
  }
}

}  // namespace
}  // namespace sortlast

namespace sortlast {
namespace {

// Skipping transparent blocks changes nothing in the image, for a sparse volume seen from
// several sides, shaded, in one brick and in several. The scalar renderer gives the same image
// bit for bit. The SIMD renderer's packets start where the skipping leaves off, and its
// accumulate step rounds per packet (a product scan across the lanes, per-lane colour sums), so
// its two images may differ by float rounding, a few units in the last place: 1e-6 here. A
// skipped sample that was not transparent would change a pixel by far more.
TEST(EmptySpaceSkipping, LeavesTheImageUnchanged) {
  const Volume v = make_cube_frame({40, 36, 30}, 2);
  const TransferFunction tf = parse_transfer_function(transfer_function_text("cube"), "cube");
  for (const Renderer renderer : {Renderer::scalar, Renderer::simd}) {
    SCOPED_TRACE(renderer == Renderer::scalar ? "scalar" : "simd");
    const double tolerance = renderer == Renderer::scalar ? 0.0 : 1e-6;
    RenderOptions on, off;
    on.renderer = off.renderer = renderer;
    off.skip_empty_space = false;
    for (const ViewSpec& view : {ViewSpec{0, 0, 1, false}, ViewSpec{33, 21, 1, false}, ViewSpec{-70, 40, 1.4, true}}) {
      const Camera cam = make_camera(view, VolumeFrame{v.dims, v.spacing}, 48, 48);
      RenderStats with_skip, without;
      const Image<RGBA32> a = render_volume(v, tf, cam, on, &with_skip);
      const Image<RGBA32> b = render_volume(v, tf, cam, off, &without);
      EXPECT_GT(count_nonblank(a), 50);
      EXPECT_LE(max_difference(a, b), tolerance);
      EXPECT_LT(with_skip.samples, without.samples / 2);
      EXPECT_LE(max_difference(test::render_in_bricks(v, 5, tf, cam, false, on),
                               test::render_in_bricks(v, 5, tf, cam, false, off)),
                tolerance);
    }
  }
}

}  // namespace
}  // namespace sortlast
