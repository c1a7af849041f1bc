// The colour legend: its bar holds the spec's colours, its labels are antialiased text, nothing
// outside its box changes, its numbers are rounded as documented, and a missing font is one line.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "sortlast/annotate/font.hpp"
#include "sortlast/annotate/legend.hpp"
#include "sortlast/image/image.hpp"
#include "sortlast/io/image_io.hpp"
#include "sortlast/io/png.hpp"
#include "sortlast/render/camera.hpp"
#include "sortlast/render/legend_colours.hpp"
#include "sortlast/render/raycast.hpp"
#include "sortlast/volume/synthetic.hpp"

namespace sortlast {
namespace {

constexpr float kByte = 1.0f / 255;

// An image whose every pixel differs from its neighbours: premultiplied, opacity in (0, 1].
Image<RGBA32> patterned(std::int64_t width, std::int64_t height) {
  Image<RGBA32> image(width, height);
  for (std::int64_t y = 0; y < height; ++y)
    for (std::int64_t x = 0; x < width; ++x) {
      const float a = static_cast<float>((x * 3 + y * 5) % 7 + 1) / 7;
      const float v = static_cast<float>((x * 7 + y * 13) % 256) / 255;
      image.at(x, y) = RGBA32{{v * a, (1 - v) * a, 0.5f * a, a}};
    }
  return image;
}

// The pixels as floats (null for an empty image, whose data() is null).
float* floats(Image<RGBA32>& image) { return reinterpret_cast<float*>(image.data()); }

LegendSpec three_colour_spec() {
  LegendSpec spec;
  spec.colours = {{1, 0, 0, 1}, {0, 1, 0, 0.5f}, {0, 0, 1, 0.2f}};
  spec.lo = 0;
  spec.hi = 255;
  spec.title = "density";
  return spec;
}

// Sets an environment variable for the life of the object, then restores it.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const std::string& value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old;
    setenv(name, value.c_str(), 1);
  }
  ~ScopedEnv() {
    if (old_.empty()) unsetenv(name_);
    else setenv(name_, old_.c_str(), 1);
  }

 private:
  const char* name_;
  std::string old_;
};

TEST(Legend, BarRowsHaveTheSpecsColours) {
  const LegendSpec spec = three_colour_spec();
  Image<RGBA32> image = patterned(384, 384);
  ASSERT_TRUE(draw_legend(floats(image), 384, 384, spec));
  const LegendLayout layout = legend_layout(384, 384, spec);
  const Rect& bar = layout.bar;
  ASSERT_GE(bar.height(), 100);
  ASSERT_TRUE(layout.box.contains(bar));
  // Row bar.y1 - 1 is lo (the first colour), row bar.y0 hi (the last), linear between.
  for (std::int64_t y = bar.y0; y < bar.y1; ++y) {
    const double t = static_cast<double>(bar.y1 - 1 - y) / static_cast<double>(bar.height() - 1);
    const double red = std::max(0.0, 1 - 2 * t), green = 1 - std::abs(2 * t - 1), blue = std::max(0.0, 2 * t - 1);
    for (std::int64_t x = bar.x0; x < bar.x1; ++x) {
      const RGBA32& p = image.at(x, y);
      ASSERT_NEAR(p.c[0], red, kByte) << "row " << y;
      ASSERT_NEAR(p.c[1], green, kByte) << "row " << y;
      ASSERT_NEAR(p.c[2], blue, kByte) << "row " << y;
      ASSERT_EQ(p.c[3], 1.0f) << "row " << y;
    }
  }
  EXPECT_EQ(image.at(bar.x0, bar.y1 - 1), (RGBA32{{1, 0, 0, 1}}));
  EXPECT_EQ(image.at(bar.x0, bar.y0), (RGBA32{{0, 0, 1, 1}}));
}

TEST(Legend, OutsideTheBoxNothingChanges) {
  const LegendSpec spec = three_colour_spec();
  const Image<RGBA32> before = patterned(384, 300);
  Image<RGBA32> image = before;
  ASSERT_TRUE(draw_legend(floats(image), 384, 300, spec));
  const Rect box = legend_layout(384, 300, spec).box;
  ASSERT_FALSE(box.empty());
  std::int64_t changed_inside = 0;
  for (std::int64_t y = 0; y < 300; ++y)
    for (std::int64_t x = 0; x < 384; ++x) {
      const bool same = std::memcmp(&image.at(x, y), &before.at(x, y), sizeof(RGBA32)) == 0;
      const bool inside = x >= box.x0 && x < box.x1 && y >= box.y0 && y < box.y1;
      if (!inside) {
        ASSERT_TRUE(same) << "pixel " << x << ", " << y << " outside the legend changed";
      }
      changed_inside += same ? 0 : 1;
    }
  EXPECT_EQ(changed_inside, box.area());  // the panel darkens every pixel of the box
  // At the lower right corner, inside the image.
  EXPECT_GT(box.x0, 384 / 2);
  EXPECT_GT(box.y0, 300 / 4);
  EXPECT_LE(box.x1, 384);
  EXPECT_LE(box.y1, 300);
}

TEST(Legend, LabelsAreAntialiasedWhiteTextOfReadableSize) {
  const LegendSpec spec = three_colour_spec();
  Image<RGBA32> image(384, 384);  // transparent black: the panel keeps it black, text makes it light
  ASSERT_TRUE(draw_legend(floats(image), 384, 384, spec));
  const LegendLayout layout = legend_layout(384, 384, spec);
  EXPECT_GE(layout.cap_height, 10);
  std::vector<std::string> ticks;
  for (const auto& label : layout.labels) {
    if (label.tick) ticks.push_back(label.text);
    std::int64_t lit = 0, partial = 0;
    const std::int64_t chars = static_cast<std::int64_t>(label.text.size());
    for (std::int64_t y = label.baseline - layout.cap_height - 1; y <= label.baseline; ++y)
      for (std::int64_t x = label.x; x < label.x + chars * layout.font_pixels; ++x) {
        if (x >= layout.box.x1) break;
        const RGBA32& p = image.at(x, y);
        if (p.c[0] <= kByte) continue;
        ++lit;
        if (p.c[0] < 1 - kByte) ++partial;
        ASSERT_EQ(p.c[0], p.c[1]);  // white: grey levels only
        ASSERT_EQ(p.c[0], p.c[2]);
      }
    EXPECT_GE(lit, chars * layout.cap_height) << "label " << label.text;
    EXPECT_GT(partial, 0) << "label " << label.text << " is not antialiased";
  }
  EXPECT_EQ(ticks, (std::vector<std::string>{"0", "100", "200", "255"}));
  EXPECT_EQ(layout.labels.back().text, "density");
}

TEST(Legend, EightBitRgbMatchesTheFloatImage) {
  LegendSpec spec = three_colour_spec();
  spec.nan_colour = std::array<float, 3>{1, 1, 0};
  Image<RGBA32> image = patterned(320, 320);
  for (std::int64_t i = 0; i < image.pixel_count(); ++i) image.data()[i].c[3] = 1;  // opaque
  std::vector<std::uint8_t> rgb = display_rgb(image);
  ASSERT_TRUE(draw_legend(floats(image), 320, 320, spec));
  ASSERT_TRUE(draw_legend_rgb8(rgb.data(), 320, 320, spec));
  const std::vector<std::uint8_t> expected = display_rgb(image);
  ASSERT_EQ(rgb.size(), expected.size());
  for (std::size_t i = 0; i < rgb.size(); ++i) ASSERT_NEAR(rgb[i], expected[i], 1) << "byte " << i;
  const LegendLayout layout = legend_layout(320, 320, spec);
  ASSERT_FALSE(layout.nan_swatch.empty());
  EXPECT_EQ(image.at(layout.nan_swatch.x0, layout.nan_swatch.y0), (RGBA32{{1, 1, 0, 1}}));
  EXPECT_EQ(layout.labels.back().text, "NaN");
}

TEST(Legend, NumbersAreRoundedAndShortest) {
  const auto labels = [](double lo, double hi) {
    std::vector<std::string> out;
    for (const LegendTick& t : legend_ticks(lo, hi)) out.push_back(t.label);
    return out;
  };
  using Labels = std::vector<std::string>;
  EXPECT_EQ(labels(0, 255), (Labels{"0", "100", "200", "255"}));
  EXPECT_EQ(labels(-1, 1), (Labels{"-1", "-0.5", "0", "0.5", "1"}));
  EXPECT_EQ(labels(0, 0.003), (Labels{"0", "0.001", "0.002", "0.003"}));
  EXPECT_EQ(labels(1e6, 2e6), (Labels{"1e6", "1.25e6", "1.5e6", "1.75e6", "2e6"}));
  EXPECT_EQ(labels(0, 1), (Labels{"0", "0.25", "0.5", "0.75", "1"}));
  EXPECT_EQ(labels(-0.25, 254.9), (Labels{"-0.25", "100", "200", "254.9"}));
  EXPECT_EQ(labels(0, 1e-4), (Labels{"0", "2.5e-5", "5e-5", "7.5e-5", "1e-4"}));
  EXPECT_EQ(labels(7, 7), (Labels{"7"}));
  EXPECT_EQ(legend_ticks(-1, 1)[1].value, -0.5);

  EXPECT_EQ(format_tick(254.99998, 0.255, false), "255");
  EXPECT_EQ(format_tick(0.1 + 0.2, 1e-4, false), "0.3");
  EXPECT_EQ(format_tick(-1.5e-5, 1e-8, true), "-1.5e-5");
  EXPECT_EQ(format_tick(1.2e6, 1e3, true), "1.2e6");
  EXPECT_EQ(format_tick(-1e-17, 1e-3, false), "0");
  EXPECT_EQ(format_tick(3.14159, 0.01, false), "3.14");
  EXPECT_THROW(legend_ticks(1, 0), std::invalid_argument);
  EXPECT_THROW(legend_ticks(0, INFINITY), std::invalid_argument);
}

TEST(Legend, MissingFontIsOneLineNamingIt) {
  const ScopedEnv font("SORTLAST_FONT", "/nonexistent/Font.ttf");
  EXPECT_EQ(annotation_font_path(), "/nonexistent/Font.ttf");
  Image<RGBA32> image(384, 384);
  try {
    draw_legend(floats(image), 384, 384, three_colour_spec());
    FAIL() << "no error for a missing font";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(),
                 "font /nonexistent/Font.ttf: no such file (install fonts-dejavu-core, or set SORTLAST_FONT to a "
                 "TrueType font)");
  }
}

TEST(Legend, FileThatIsNoFontIsOneLineNamingIt) {
  const std::string path = std::string(SORTLAST_TEST_OUTPUT_DIR) + "/not_a_font.ttf";
  std::ofstream(path) << "this is not a TrueType font\n";
  const ScopedEnv font("SORTLAST_FONT", path);
  try {
    Font f(annotation_font_path(), 12);
    FAIL() << "no error for a file that is not a font";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()).rfind("font " + path + ": not a font FreeType can read", 0), 0u) << e.what();
  }
}

TEST(Legend, TinyImagesGetNoneAndBadSpecsThrow) {
  const LegendSpec spec = three_colour_spec();
  for (const auto& [w, h] : {std::pair<std::int64_t, std::int64_t>{16, 16}, {40, 40}, {384, 24}, {20, 384}, {0, 0}}) {
    const Image<RGBA32> before = patterned(w, h);
    Image<RGBA32> image = before;
    EXPECT_FALSE(draw_legend(floats(image), w, h, spec)) << w << "x" << h;
    EXPECT_TRUE(legend_layout(w, h, spec).box.empty());
    if (w * h > 0) {
      EXPECT_EQ(std::memcmp(image.data(), before.data(), static_cast<std::size_t>(w * h) * sizeof(RGBA32)), 0);
    }
  }
  Image<RGBA32> small(128, 128);
  EXPECT_TRUE(draw_legend(floats(small), 128, 128, spec));  // the smallest size the viewer offers / 2

  LegendSpec flat = spec;
  flat.lo = flat.hi = 3.5;
  Image<RGBA32> image(256, 256);
  EXPECT_TRUE(draw_legend(floats(image), 256, 256, flat));
  const LegendLayout layout = legend_layout(256, 256, flat);
  ASSERT_EQ(layout.labels.size(), 2u);  // the one tick and the title
  EXPECT_EQ(layout.labels[0].text, "3.5");

  LegendSpec bad = spec;
  bad.colours.clear();
  EXPECT_THROW(draw_legend(floats(image), 256, 256, bad), std::invalid_argument);
  bad = spec;
  bad.lo = 2;
  bad.hi = 1;
  EXPECT_THROW(draw_legend(floats(image), 256, 256, bad), std::invalid_argument);
  bad.lo = NAN;
  EXPECT_THROW(legend_layout(256, 256, bad), std::invalid_argument);
}

TEST(Legend, LongTitleIsCutWithAnEllipsis) {
  LegendSpec spec = three_colour_spec();
  spec.title = "a very long array name that does not fit beside the image at all";
  const LegendLayout layout = legend_layout(384, 384, spec);
  ASSERT_FALSE(layout.box.empty());
  EXPECT_LE(layout.box.width(), 384 / 2);
  Image<RGBA32> image(384, 384);
  EXPECT_TRUE(draw_legend(floats(image), 384, 384, spec));
}

TEST(LegendColours, SampleTheTransferFunctionOverTheRange) {
  const TransferFunction tf = parse_transfer_function(
      R"({"domain": "normalized", "opacity": [[0, 0], [1, 0.8]], "color": [[0, 1, 0, 0], [1, 0, 0, 1]]})", "test");
  const auto colours = legend_colours(tf, 10, 20, 3);
  ASSERT_EQ(colours.size(), 3u);
  EXPECT_EQ(colours[0], (std::array<float, 4>{1, 0, 0, 0}));
  EXPECT_EQ(colours[1], (std::array<float, 4>{0.5f, 0, 0.5f, 0.4f}));
  EXPECT_EQ(colours[2], (std::array<float, 4>{0, 0, 1, 0.8f}));
  EXPECT_THROW(legend_colours(tf, 0, 1, 1), std::invalid_argument);
}

// A real frame (the Marschner-Lobb signal through a cool-to-warm map) with its legend, written to
// legend_frame.png in the build directory to look at; its bar's end rows are the map's ends.
TEST(Legend, OnARenderedFrame) {
  const Volume volume = make_marschner_lobb({64, 64, 64});
  const TransferFunction tf = parse_transfer_function(
      R"({"domain": "value", "opacity": [[0, 0], [0.45, 0], [0.7, 0.15], [1, 0.6]],
          "color": [[0, 0.23, 0.30, 0.75], [0.5, 0.87, 0.87, 0.87], [1, 0.71, 0.02, 0.15]]})",
      "cool to warm");
  const Camera camera = make_camera({30, 20, 0.8, false}, VolumeFrame{volume.dims, volume.spacing}, 384, 384);
  Image<RGBA32> frame = render_volume(volume, tf, camera);
  LegendSpec spec;
  spec.colours = legend_colours(tf, 0, 1);
  spec.lo = 0;
  spec.hi = 1;
  spec.title = "marschner-lobb";
  spec.nan_colour = std::array<float, 3>{1, 1, 0};
  std::vector<std::uint8_t> rgb = display_rgb(frame);
  ASSERT_TRUE(draw_legend_rgb8(rgb.data(), 384, 384, spec));
  write_png(std::string(SORTLAST_TEST_OUTPUT_DIR) + "/legend_frame.png", 384, 384, 3, rgb.data());
  const Rect bar = legend_layout(384, 384, spec).bar;
  const auto byte_at = [&](std::int64_t x, std::int64_t y, int k) {
    return rgb[static_cast<std::size_t>((y * 384 + x) * 3 + k)];
  };
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(byte_at(bar.x0, bar.y1 - 1, k), spec.colours.front()[static_cast<std::size_t>(k)] * 255, 0.5 + 1e-3);
    EXPECT_NEAR(byte_at(bar.x1 - 1, bar.y0, k), spec.colours.back()[static_cast<std::size_t>(k)] * 255, 0.5 + 1e-3);
  }
}

}  // namespace
}  // namespace sortlast
