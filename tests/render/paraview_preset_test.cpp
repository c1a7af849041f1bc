// ParaView presets: colours and opacities against VTK's own (paraview_preset_reference.hpp, made
// by paraview_preset_reference.py), the piecewise-linear TransferFunction against the preset
// within 1/255, an RGB preset against the same native transfer function (table and image),
// --transfer file:NAME, malformed presets, and export -> import. The ParaViewShipped tests run
// from paraview_preset_paraview_test.py, which hands them ParaView's own presets.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "paraview_preset_reference.hpp"
#include "render_helpers.hpp"
#include "sortlast/render/camera.hpp"
#include "sortlast/render/paraview_preset.hpp"
#include "sortlast/render/raycast.hpp"
#include "sortlast/render/transfer_function.hpp"
#include "sortlast/volume/synthetic.hpp"

namespace sortlast {
namespace {

constexpr double kByte = 1.0 / 255;

std::string flat(const std::vector<std::array<double, 4>>& nodes) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& n : nodes)
    for (const double v : n) a.push_back(v);
  return a.dump();
}

std::string preset_json(const test::VtkColorCase& c) {
  return R"({"Name": ")" + c.name + R"(", "ColorSpace": ")" + c.color_space + R"(", "HSVWrap": )" +
         std::to_string(c.hsv_wrap) + R"(, "RGBPoints": )" + flat(c.nodes) + "}";
}

std::filesystem::path temp_file(const std::string& name, const std::string& text) {
  const auto path = std::filesystem::temp_directory_path() / ("sortlast_preset_" + std::to_string(::getpid()) + "_" + name);
  std::ofstream(path) << text;
  return path;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(ParaViewPreset, ColorsMatchVtk) {
  for (const auto& c : test::vtk_color_cases()) {
    SCOPED_TRACE(c.name);
    const ParaViewPreset preset = parse_paraview_preset(preset_json(c), "", c.name);
    const TransferFunction tf = paraview_transfer_function(preset);
    const double lo = c.nodes.front()[0], hi = c.nodes.back()[0];
    for (const auto& s : c.samples) {
      const auto ours = preset.color_at(s[0]);
      const auto table = tf.evaluate(s[0], lo, hi);
      for (int k = 0; k < 3; ++k) {
        EXPECT_NEAR(ours[k], s[k + 1], 1e-9) << "x " << s[0] << " channel " << k;
        EXPECT_NEAR(table[k], s[k + 1], kByte) << "x " << s[0] << " channel " << k;
      }
    }
  }
}

TEST(ParaViewPreset, OpacityMatchesVtkPiecewiseFunction) {
  const std::string text = R"({"RGBPoints": [0, 1, 1, 1, 1, 1, 1, 1], "Points": )" + flat(test::kVtkOpacityNodes) + "}";
  const ParaViewPreset preset = parse_paraview_preset(text, "", "opacity");
  const TransferFunction tf = paraview_transfer_function(preset);
  const double lo = test::kVtkOpacityNodes.front()[0], hi = test::kVtkOpacityNodes.back()[0];
  for (const auto& s : test::kVtkOpacitySamples) {
    EXPECT_NEAR(preset.opacity_at(s[0]), s[1], 1e-9) << "x " << s[0];
    EXPECT_NEAR(tf.evaluate(s[0], lo, hi)[3], s[1], kByte) << "x " << s[0];
  }
}

// Between VTK's sample points too: the sampled curves stay within 1/255 of the exact ones.
TEST(ParaViewPreset, SampledCurvesStayWithinOneLevel) {
  for (const auto& c : test::vtk_color_cases()) {
    SCOPED_TRACE(c.name);
    const ParaViewPreset preset = parse_paraview_preset(preset_json(c), "", c.name);
    const TransferFunction tf = paraview_transfer_function(preset);
    const double lo = c.nodes.front()[0], hi = c.nodes.back()[0];
    EXPECT_LT(tf.color.size(), 200u);
    for (int i = 0; i <= 4000; ++i) {
      const double x = lo + (hi - lo) * i / 4000.0;
      const auto exact = preset.color_at(x);
      const auto table = tf.evaluate(x, lo, hi);
      // Just after a jump (Step, a repeated x) the sampled curve takes 1e-7 of the range to jump.
      const bool near_node = std::any_of(c.nodes.begin(), c.nodes.end(), [&](const std::array<double, 4>& n) {
        return x > n[0] && x - n[0] < 1e-6 * (hi - lo);
      });
      if (near_node) continue;
      for (int k = 0; k < 3; ++k) ASSERT_NEAR(table[k], exact[k], kByte) << "x " << x;
    }
  }
}

TEST(ParaViewPreset, RgbPresetKeepsItsPoints) {
  const ParaViewPreset p = parse_paraview_preset(
      R"([{"Name": "ramp", "ColorSpace": "RGB", "RGBPoints": [100, 0, 0, 0, 150, 1, 0.5, 0, 300, 1, 1, 1],
           "Points": [100, 0, 0.5, 0, 200, 0.5, 0.5, 0, 300, 1, 0.5, 0], "NanColor": [1, 0, 1]}])",
      "", "ramp.json");
  const TransferFunction tf = paraview_transfer_function(p);
  EXPECT_TRUE(tf.normalized);
  EXPECT_EQ(tf.name, "ramp");
  ASSERT_TRUE(tf.nan_color.has_value());
  EXPECT_EQ(*tf.nan_color, (std::array<double, 3>{1, 0, 1}));
  ASSERT_EQ(tf.color.size(), 3u);
  EXPECT_EQ(tf.color[1], (std::array<double, 4>{0.25, 1, 0.5, 0}));
  ASSERT_EQ(tf.opacity.size(), 3u);
  EXPECT_EQ(tf.opacity[1], (std::array<double, 2>{0.5, 0.5}));
}

// A preset with no Points has ParaView's default opacity for a new map: 0 to 1 over the range.
TEST(ParaViewPreset, NoPointsIsALinearRamp) {
  const TransferFunction tf = parse_transfer_function(R"({"RGBPoints": [0, 0, 0, 1, 1, 1, 0, 0]})", "t");
  ASSERT_EQ(tf.opacity.size(), 2u);
  EXPECT_NEAR(tf.evaluate(25, 0, 100)[3], 0.25, 1e-12);
  // No ColorSpace: Diverging, as a new ParaView colour map has it (white between blue and red).
  const auto mid = tf.evaluate(50, 0, 100);
  EXPECT_GT(std::min({mid[0], mid[1], mid[2]}), 0.8);
}

// The same curves as a native transfer function and as a ParaView RGB preset over other x units:
// the same renderer table and the same image.
TEST(ParaViewPreset, RgbPresetRendersAsTheNativeTransferFunction) {
  const TransferFunction native = parse_transfer_function(
      R"({"domain": "normalized", "opacity": [[0, 0], [0.3, 0], [0.5, 0.6], [1, 0.9]],
          "color": [[0, 0.4, 0.7, 1.0], [0.6, 1.0, 0.3, 0.2], [1, 0.9, 0.95, 1.0]]})",
      "native");
  const TransferFunction preset = parse_transfer_function(
      R"([{"Name": "same", "ColorSpace": "RGB", "RGBPoints": [10, 0.4, 0.7, 1.0, 22, 1.0, 0.3, 0.2, 30, 0.9, 0.95, 1.0],
           "Points": [-1, 0, 0.5, 0, -0.4, 0, 0.5, 0, 0, 0.6, 0.5, 0, 1, 0.9, 0.5, 0]}])",
      "preset");
  for (int i = 0; i < 4096; ++i) {
    const double v = -5 + 20.0 * i / 4095;
    const auto a = native.evaluate(v, -5, 15), b = preset.evaluate(v, -5, 15);
    for (int k = 0; k < 4; ++k) ASSERT_NEAR(a[k], b[k], 1e-12) << "value " << v;
  }
  const Volume v = make_cube_frame({32, 30, 24}, 3);
  const Camera cam = make_camera({30, 20, 1, false}, VolumeFrame{v.dims, v.spacing}, 48, 48);
  const Image<RGBA32> a = render_volume(v, native, cam, {});
  const Image<RGBA32> b = render_volume(v, preset, cam, {});
  EXPECT_GT(count_nonblank(a), 200);
  EXPECT_LE(test::max_difference(a, b), kByte);
}

TEST(ParaViewPreset, FileAndName) {
  const auto path = temp_file("two.json", R"([{"Name": "first", "RGBPoints": [0, 1, 0, 0, 1, 1, 0, 0]},
      {"Name": "second", "ColorSpace": "RGB", "RGBPoints": [0, 0, 1, 0, 1, 0, 1, 0]}])");
  const auto green = parse_transfer_function(transfer_function_text(path.string() + ":second"), "t");
  EXPECT_EQ(green.name, "second");
  EXPECT_EQ(green.evaluate(0.5, 0, 1)[1], 1.0);
  // Without a name: the file's first preset.
  EXPECT_EQ(parse_transfer_function(transfer_function_text(path.string()), "t").name, "first");
  EXPECT_EQ(paraview_preset_names(R"([{"Name": "a", "RGBPoints": [0, 0, 0, 0]}, {"Name": "b"}])", "t"),
            (std::vector<std::string>{"a", "b"}));
  const std::string unknown = error_of([&] { transfer_function_text(path.string() + ":third"); });
  EXPECT_NE(unknown.find(path.string() + ": no preset named \"third\" (the file has \"first\", \"second\")"),
            std::string::npos)
      << unknown;
  EXPECT_NE(error_of([&] { transfer_function_text(path.string() + ":"); }).find("no preset name"), std::string::npos);
  std::filesystem::remove(path);
}

TEST(ParaViewPreset, MalformedPresets) {
  const auto expect = [](const std::string& text, const std::string& part) {
    const std::string e = error_of([&] { parse_transfer_function(text, "p.json"); });
    EXPECT_NE(e.find(part), std::string::npos) << text << " -> " << e;
    EXPECT_EQ(e.rfind("p.json", 0), 0u) << e;
  };
  expect("[]", "empty array");
  expect("[1]", "not a JSON object");
  expect(R"([{"Name": "x"}])", "missing \"RGBPoints\"");
  expect(R"([{"Name": "cats", "IndexedColors": [1, 0, 0]}])", "categorical");
  expect(R"({"RGBPoints": [0, 1, 0]})", "four per point");
  expect(R"({"RGBPoints": [0, 1, 0, 2]})", "outside [0, 1]");
  expect(R"({"RGBPoints": [1, 1, 0, 0, 0, 1, 0, 0]})", "must not decrease");
  expect(R"({"RGBPoints": [1, 1, 0, 0, 1, 1, 0, 0]})", "span a range");
  expect(R"({"RGBPoints": [0, 1, 0, "a"]})", "must be a number");
  expect(R"({"RGBPoints": [0, 1, 0, 0], "Points": [0, 0.5, 0.5, 1.5]})", "outside [0, 1]");
  expect(R"({"RGBPoints": [0, 1, 0, 0], "NanColor": [1, 0]})", "\"NanColor\" must be [r, g, b]");
  expect(R"({"RGBPoints": [0, 1, 0, 0], "ColorSpace": "Lab/CIEDE2000"})", "not supported");
  expect(R"({"RGBPoints": [0, 1, 0, 0], "UseLogScale": 1})", "log-scaled");
  expect(R"({"RGBPoints": [0, 1, 0, 0], "HSVWrap": "yes"})", "HSVWrap");
  EXPECT_NE(error_of([] { parse_paraview_preset(R"([{"Name": 3, "RGBPoints": [0, 0, 0, 0]}])", "", "p.json"); })
                .find("\"Name\" must be a string"),
            std::string::npos);
}

// Our own JSON keeps working and carries a name and a NaN colour.
TEST(ParaViewPreset, NativeNameAndNanColor) {
  const TransferFunction tf = parse_transfer_function(R"({"opacity": [[0, 1]], "name": "n", "nan_color": [0, 1, 0]})", "t");
  EXPECT_EQ(tf.name, "n");
  ASSERT_TRUE(tf.nan_color.has_value());
  EXPECT_EQ((*tf.nan_color)[1], 1.0);
  EXPECT_NE(error_of([] { parse_transfer_function(R"({"opacity": [[0, 1]], "nan_color": [0, 2, 0]})", "t"); })
                .find("\"nan_color\" has a channel outside"),
            std::string::npos);
}

// Export, then import: the same colours and opacities over the export's range.
TEST(ParaViewPreset, ExportImportRoundTrip) {
  for (const std::string name : {"ct-bone", "mri", "cube"}) {
    SCOPED_TRACE(name);
    TransferFunction tf = parse_transfer_function(transfer_function_text(name), name);
    tf.nan_color = std::array<double, 3>{0.25, 0.5, 0.75};
    const double lo = name == "ct-bone" ? -1024 : 3, hi = name == "ct-bone" ? 3071 : 250;
    const std::string text = paraview_preset_json(tf, "exported " + name, lo, hi);
    const TransferFunction back = parse_transfer_function(text, "exported");
    EXPECT_EQ(back.name, "exported " + name);
    EXPECT_EQ(back.nan_color, tf.nan_color);
    const nlohmann::json j = nlohmann::json::parse(text);
    EXPECT_EQ(j[0]["ColorSpace"], "RGB");
    EXPECT_EQ(j[0]["RGBPoints"][0], lo);
    EXPECT_EQ(j[0]["Points"][j[0]["Points"].size() - 4], hi);
    for (int i = 0; i <= 1000; ++i) {
      const double v = lo + (hi - lo) * i / 1000;
      const auto a = tf.evaluate(v, lo, hi), b = back.evaluate(v, lo, hi);
      for (int k = 0; k < 4; ++k) ASSERT_NEAR(a[k], b[k], 1e-9) << "value " << v;
    }
  }
  EXPECT_THROW(paraview_preset_json(TransferFunction{}, "x", 1, 1), std::invalid_argument);
}

// ---- ParaView's own presets, handed over by paraview_preset_paraview_test.py -----------------

std::filesystem::path shipped_dir() {
  const char* dir = std::getenv("SORTLAST_PARAVIEW_PRESET_DIR");
  return dir ? std::filesystem::path(dir) : std::filesystem::path();
}

nlohmann::json read_json(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path.string() + ": cannot read");
  return nlohmann::json::parse(in);
}

// Every shipped preset with RGBPoints, chosen by --transfer file:NAME, against the colours that
// ParaView's own colour map gives after ApplyPreset(name, rescale) over the reference's range.
TEST(ParaViewShipped, ImportMatchesParaView) {
  if (shipped_dir().empty()) GTEST_SKIP() << "run by paraview_preset_paraview_test.py";
  const auto presets = shipped_dir() / "presets.json";
  const nlohmann::json reference = read_json(shipped_dir() / "reference.json");
  const double lo = reference["range"][0], hi = reference["range"][1];
  ASSERT_GT(reference["presets"].size(), 100u);
  for (const auto& r : reference["presets"]) {
    const std::string name = r["name"];
    SCOPED_TRACE(name);
    const TransferFunction tf = parse_transfer_function(transfer_function_text(presets.string() + ":" + name), name);
    for (const auto& s : r["samples"]) {
      const auto c = tf.evaluate(s[0].get<double>(), lo, hi);
      for (int k = 0; k < 3; ++k) ASSERT_NEAR(c[k], s[k + 1].get<double>(), kByte) << "x " << s[0];
      ASSERT_NEAR(c[3], s[4].get<double>(), kByte) << "opacity at x " << s[0];
    }
  }
}

// Files for ParaView to import: two exports and the points they must give.
TEST(ParaViewShipped, WriteExports) {
  if (shipped_dir().empty()) GTEST_SKIP() << "run by paraview_preset_paraview_test.py";
  TransferFunction tf = parse_transfer_function(transfer_function_text("ct-skin"), "ct-skin");
  tf.nan_color = std::array<double, 3>{1, 0, 0};
  std::ofstream(shipped_dir() / "export_ct_skin.json") << paraview_preset_json(tf, "sortlast ct-skin", -1024, 3071);
  const TransferFunction viridis = parse_transfer_function(
      transfer_function_text((shipped_dir() / "presets.json").string() + ":Viridis (matplotlib)"), "viridis");
  std::ofstream(shipped_dir() / "export_viridis.json") << paraview_preset_json(viridis, "sortlast viridis", 0, 255);
  ASSERT_TRUE(std::filesystem::exists(shipped_dir() / "export_viridis.json"));
}

}  // namespace
}  // namespace sortlast
