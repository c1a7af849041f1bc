// sortlast._render: the public rendering API (sortlast/render.hpp) for Python, beside _core.
// A NumPy array of the caller's brick is read where it is (the Python side makes sure it is
// C-contiguous and of a voxel type, agreeing any refusal over the ranks first); mpi4py
// communicators arrive as their Fortran handles (comm.py2f()).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "settings_table.hpp"

#include <sortlast/render.hpp>

#include <array>
#include <cstring>
#include <optional>
#include <string>
#include <tuple>
#include <vector>

namespace py = pybind11;
namespace sl = sortlast::api;

namespace {

using Point = std::tuple<double, double, double, double, double>;  // value, r, g, b, opacity

// The voxel type whose name is the array's dtype name (render.hpp's one list).
sl::VoxelType voxel_type_of(const py::array& a) {
  const std::string dtype = py::str(py::object(a.dtype()));
  std::string names;
  for (const sl::VoxelType t : sl::voxel_types()) {
    if (sl::voxel_type_name(t) == dtype) return t;
    names += (names.empty() ? "" : ", ") + std::string(sl::voxel_type_name(t));
  }
  throw sl::Error("a brick of dtype " + dtype + " (expected " + names + ")");
}

using Settings = std::vector<std::pair<std::string, std::string>>;  // (name, text) of settings_table()'s rows

// The settings of a new renderer: the size, the transfer function (a name or points) and the
// table's settings given as text, each checked by its row (throwing Error naming it).
sl::RenderSettings settings_of(std::int64_t width, std::int64_t height, const std::optional<std::string>& transfer,
                               const std::optional<std::vector<Point>>& points, const Settings& texts) {
  sl::RenderSettings s;
  s.width = width;
  s.height = height;
  if (transfer) s.transfer = *transfer;
  if (points)
    for (const auto& [value, r, g, b, opacity] : *points) s.transfer_points.push_back({value, r, g, b, opacity});
  for (const auto& [name, text] : texts) sl::set_setting(s, name, text);
  return s;
}

class PyRenderer {
 public:
  // Over this rank's C-contiguous `array` (the voxels of box `lo`..`hi` grown by `ghost`).
  PyRenderer(std::int64_t comm_f, const py::array& array, std::array<std::int64_t, 3> lo,
             std::array<std::int64_t, 3> hi, std::array<std::int64_t, 3> dims, std::array<double, 3> spacing,
             int ghost, sl::RenderSettings settings)
      : array_(array),
        renderer_(MPI_Comm_f2c(static_cast<MPI_Fint>(comm_f)),
                  sl::BrickSource{array.size() > 0 ? array.data() : nullptr, voxel_type_of(array), sl::Box{lo, hi},
                                  dims, spacing, ghost},
                  std::move(settings)) {}
  // Over a named volume or a file, every rank reading its own k-d brick.
  PyRenderer(std::int64_t comm_f, const std::string& volume, const std::string& data_dir,
             std::array<double, 3> rays_along, const std::string& array_name, sl::RenderSettings settings)
      : renderer_(MPI_Comm_f2c(static_cast<MPI_Fint>(comm_f)),
                  sl::VolumeSource{volume, data_dir, rays_along, array_name}, std::move(settings)) {}

  // One frame, collectively: an (H, W, 4) float32 array on `root`, None elsewhere.
  py::object render(double azimuth, double elevation, double zoom, bool perspective, int root) {
    sl::RenderedFrame frame;
    {
      py::gil_scoped_release unlocked;
      frame = renderer_.render({azimuth, elevation, zoom, perspective}, {root, false});
    }
    if (frame.pixels.empty()) return py::none();
    py::array_t<float> out(std::vector<py::ssize_t>{frame.height, frame.width, 4});
    std::memcpy(out.mutable_data(), frame.pixels.data(), frame.pixels.size_bytes());
    return std::move(out);
  }

  // The brick's voxels changed (in `array`, or the array given before when None).
  void set_volume(const std::string& volume) {
    py::gil_scoped_release unlocked;
    renderer_.set_volume(volume);
  }
  void prefetch_volume(const std::string& volume) { renderer_.prefetch_volume(volume); }

  void update(const std::optional<py::array>& array) {
    if (array) array_ = *array;
    const void* voxels = array_.size() > 0 ? array_.data() : nullptr;
    py::gil_scoped_release unlocked;
    renderer_.update(voxels);
  }

  void set_transfer(const std::optional<std::string>& transfer, const std::optional<std::vector<Point>>& points) {
    if (points) {
      std::vector<sl::TransferPoint> p;
      for (const auto& [value, r, g, b, opacity] : *points) p.push_back({value, r, g, b, opacity});
      renderer_.set_transfer(p);
    } else {
      renderer_.set_transfer(transfer.value_or("ct-skin"));
    }
  }

  // The settings of the frames to come, collectively (see sortlast/render.hpp).
  void set_size(std::int64_t width, std::int64_t height) {
    py::gil_scoped_release unlocked;
    renderer_.set_size(width, height);
  }
  // The named settings (as text), collectively; a rank whose texts its rows refuse takes its
  // part in the others' change, which then fails on every rank with its message.
  void set_settings(const Settings& texts) {
    sl::RenderSettings next = renderer_.settings();
    std::string problem;
    try {
      for (const auto& [name, text] : texts) sl::set_setting(next, name, text);
    } catch (const sl::Error& e) {
      problem = e.what();
    }
    py::gil_scoped_release unlocked;
    if (!problem.empty()) renderer_.refuse_settings(problem);
    renderer_.set_settings(next);
  }
  // This rank's part in a setter of the others that it refuses (its arguments are unusable).
  void refuse_settings(const std::string& reason) {
    py::gil_scoped_release unlocked;
    renderer_.refuse_settings(reason);
  }

  // Every setting of the table, by name, as text (sortlast/_settings.py types them).
  py::dict settings() const {
    py::dict d;
    for (const sl::SettingInfo& info : sl::settings_table())
      d[py::str(std::string(info.name))] = sl::setting_text(renderer_.settings(), info.name);
    return d;
  }

  py::dict stats() const {
    const sl::RenderStats& s = renderer_.stats();
    py::dict d;
    d["t_frame"] = s.t_frame;
    d["t_render"] = s.t_render;
    d["t_composite"] = s.t_composite;
    d["samples"] = s.samples;
    d["rank_t_render"] = s.rank_t_render;
    d["rank_rendered"] = s.rank_rendered;
    d["ranks_compositing"] = s.ranks_compositing;
    return d;
  }

  const sl::Renderer& get() const { return renderer_; }

 private:
  py::array array_;  // kept alive while the renderer may read it
  sl::Renderer renderer_;
};

}  // namespace

PYBIND11_MODULE(_render, m) {
  m.doc() = "sortlast's renderer (use the sortlast package, not this module)";
  py::register_exception<sl::Error>(m, "Error", PyExc_ValueError);
  py::class_<PyRenderer>(m, "Renderer")
      .def(py::init([](std::int64_t comm_f, const py::array& array, std::array<std::int64_t, 3> lo,
                       std::array<std::int64_t, 3> hi, std::array<std::int64_t, 3> dims, std::array<double, 3> spacing,
                       int ghost, std::int64_t width, std::int64_t height, std::optional<std::string> transfer,
                       std::optional<std::vector<Point>> points, const Settings& settings) {
             return new PyRenderer(comm_f, array, lo, hi, dims, spacing, ghost,
                                   settings_of(width, height, transfer, points, settings));
           }),
           py::arg("comm_f"), py::arg("array"), py::arg("lo"), py::arg("hi"), py::arg("dims"), py::arg("spacing"),
           py::arg("ghost"), py::arg("width"), py::arg("height"), py::arg("transfer"), py::arg("points"),
           py::arg("settings"))
      .def(py::init([](std::int64_t comm_f, const std::string& volume, const std::string& data_dir,
                       std::array<double, 3> rays_along, const std::string& array_name, std::int64_t width,
                       std::int64_t height, std::optional<std::string> transfer,
                       std::optional<std::vector<Point>> points, const Settings& settings) {
             return new PyRenderer(comm_f, volume, data_dir, rays_along, array_name,
                                   settings_of(width, height, transfer, points, settings));
           }),
           py::arg("comm_f"), py::arg("volume"), py::arg("data_dir"), py::arg("rays_along"), py::arg("array_name"),
           py::arg("width"),
           py::arg("height"), py::arg("transfer"), py::arg("points"), py::arg("settings"))
      .def("render", &PyRenderer::render, py::arg("azimuth"), py::arg("elevation"), py::arg("zoom"),
           py::arg("perspective"), py::arg("root"))
      .def("update", &PyRenderer::update, py::arg("array") = py::none())
      .def("set_volume", &PyRenderer::set_volume, py::arg("volume"))
      .def("prefetch_volume", &PyRenderer::prefetch_volume, py::arg("volume"))
      .def("set_transfer", &PyRenderer::set_transfer, py::arg("transfer"), py::arg("points"))
      .def("set_size", &PyRenderer::set_size, py::arg("width"), py::arg("height"))
      .def("set_settings", &PyRenderer::set_settings, py::arg("settings"))
      .def("refuse_settings", &PyRenderer::refuse_settings, py::arg("reason"))
      .def_property_readonly("settings", &PyRenderer::settings)
      .def_property_readonly("width", [](const PyRenderer& r) { return r.get().width(); })
      .def_property_readonly("height", [](const PyRenderer& r) { return r.get().height(); })
      .def_property_readonly("threads", [](const PyRenderer& r) { return r.get().threads(); })
      .def_property_readonly("stats", &PyRenderer::stats)
      .def_property_readonly("rank", [](const PyRenderer& r) { return r.get().rank(); })
      .def_property_readonly("size", [](const PyRenderer& r) { return r.get().size(); });
  m.def("settings_table", [] { return sortlast_python::table_of(sl::settings_table(), sl::setting_choices); },
        "The Renderer's settings' rows: name, type, help, compositing, per_frame, choices");
  m.def("voxel_types", [] {
    std::vector<std::string> names;
    for (const sl::VoxelType t : sl::voxel_types()) names.emplace_back(sl::voxel_type_name(t));
    return names;
  });
  m.def(
      "write_png",
      [](const std::string& path, const py::array& image) {
        if (!image.dtype().is(py::dtype::of<float>()) || image.ndim() != 3 || image.shape(2) != 4 ||
            !(image.flags() & py::array::c_style))
          throw sl::Error("write_png: the image must be a C-contiguous (H, W, 4) float32 array, as render() returns; "
                          "this one is " + std::string(py::str(image.dtype())) + " of shape " +
                          std::string(py::str(py::tuple(py::cast(std::vector<py::ssize_t>(
                              image.shape(), image.shape() + image.ndim()))))));
        const auto* rgba = static_cast<const float*>(image.data());
        const std::int64_t height = image.shape(0), width = image.shape(1);
        py::gil_scoped_release unlocked;
        sl::write_png(path, rgba, width, height);
      },
      py::arg("path"), py::arg("image"));
}
