// sortlast._render: the public rendering API (sortlast/render.hpp) for Python, beside _core.
// A NumPy array of the caller's brick is read where it is (the Python side makes sure it is
// C-contiguous and of a voxel type, agreeing any refusal over the ranks first); mpi4py
// communicators arrive as their Fortran handles (comm.py2f()).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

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

sl::VoxelType voxel_type_of(const py::array& a) {
  if (a.dtype().is(py::dtype::of<std::uint8_t>())) return sl::VoxelType::uint8;
  if (a.dtype().is(py::dtype::of<std::int8_t>())) return sl::VoxelType::int8;
  if (a.dtype().is(py::dtype::of<std::uint16_t>())) return sl::VoxelType::uint16;
  if (a.dtype().is(py::dtype::of<std::int16_t>())) return sl::VoxelType::int16;
  if (a.dtype().is(py::dtype::of<float>())) return sl::VoxelType::float32;
  throw sl::Error("a brick of dtype " + std::string(py::str(a.dtype())) +
                  " (expected uint8, int8, uint16, int16 or float32)");
}

sl::RenderSettings settings_of(std::int64_t width, std::int64_t height, const std::optional<std::string>& transfer,
                               const std::optional<std::vector<Point>>& points, const std::string& method,
                               int threads) {
  sl::RenderSettings s;
  s.width = width;
  s.height = height;
  if (transfer) s.transfer = *transfer;
  if (points)
    for (const auto& [value, r, g, b, opacity] : *points) s.transfer_points.push_back({value, r, g, b, opacity});
  s.method = method;
  s.threads = threads;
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
             std::array<double, 3> rays_along, sl::RenderSettings settings)
      : renderer_(MPI_Comm_f2c(static_cast<MPI_Fint>(comm_f)), sl::VolumeSource{volume, data_dir, rays_along},
                  std::move(settings)) {}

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
  void set_method(const std::string& method) {
    py::gil_scoped_release unlocked;
    renderer_.set_method(method);
  }
  void set_options(const sl::Options& options) {
    py::gil_scoped_release unlocked;
    renderer_.set_options(options);
  }
  void set_threads(int threads) {
    py::gil_scoped_release unlocked;
    renderer_.set_threads(threads);
  }
  // This rank's part in a setter of the others that it refuses (its arguments are unusable).
  void refuse_settings(const std::string& reason) {
    py::gil_scoped_release unlocked;
    renderer_.refuse_settings(reason);
  }

  py::dict options() const {
    const sl::Options o = renderer_.options();
    py::dict d;
    d["method"] = o.method;
    d["background"] = o.background.empty() ? py::object(py::none()) : py::object(py::tuple(py::cast(o.background)));
    d["remainder"] = o.remainder;
    d["radix"] = py::tuple(py::cast(o.radix));
    d["wire"] = o.wire;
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
                       std::optional<std::vector<Point>> points, const std::string& method, int threads) {
             return new PyRenderer(comm_f, array, lo, hi, dims, spacing, ghost,
                                   settings_of(width, height, transfer, points, method, threads));
           }),
           py::arg("comm_f"), py::arg("array"), py::arg("lo"), py::arg("hi"), py::arg("dims"), py::arg("spacing"),
           py::arg("ghost"), py::arg("width"), py::arg("height"), py::arg("transfer"), py::arg("points"),
           py::arg("method"), py::arg("threads"))
      .def(py::init([](std::int64_t comm_f, const std::string& volume, const std::string& data_dir,
                       std::array<double, 3> rays_along, std::int64_t width, std::int64_t height,
                       std::optional<std::string> transfer, std::optional<std::vector<Point>> points,
                       const std::string& method, int threads) {
             return new PyRenderer(comm_f, volume, data_dir, rays_along,
                                   settings_of(width, height, transfer, points, method, threads));
           }),
           py::arg("comm_f"), py::arg("volume"), py::arg("data_dir"), py::arg("rays_along"), py::arg("width"),
           py::arg("height"),
           py::arg("transfer"), py::arg("points"), py::arg("method"), py::arg("threads"))
      .def("render", &PyRenderer::render, py::arg("azimuth"), py::arg("elevation"), py::arg("zoom"),
           py::arg("perspective"), py::arg("root"))
      .def("update", &PyRenderer::update, py::arg("array") = py::none())
      .def("set_transfer", &PyRenderer::set_transfer, py::arg("transfer"), py::arg("points"))
      .def("set_size", &PyRenderer::set_size, py::arg("width"), py::arg("height"))
      .def("set_method", &PyRenderer::set_method, py::arg("method"))
      .def("set_options",
           [](PyRenderer& r, const std::string& method, std::vector<double> background, const std::string& remainder,
              std::vector<int> radix, const std::string& wire) {
             r.set_options(sl::Options{method, std::move(background), remainder, std::move(radix), wire});
           },
           py::arg("method"), py::arg("background"), py::arg("remainder"), py::arg("radix"), py::arg("wire"))
      .def("set_threads", &PyRenderer::set_threads, py::arg("threads"))
      .def("refuse_settings", &PyRenderer::refuse_settings, py::arg("reason"))
      .def_property_readonly("options", &PyRenderer::options)
      .def_property_readonly("width", [](const PyRenderer& r) { return r.get().width(); })
      .def_property_readonly("height", [](const PyRenderer& r) { return r.get().height(); })
      .def_property_readonly("threads", [](const PyRenderer& r) { return r.get().threads(); })
      .def_property_readonly("stats", &PyRenderer::stats)
      .def_property_readonly("rank", [](const PyRenderer& r) { return r.get().rank(); })
      .def_property_readonly("size", [](const PyRenderer& r) { return r.get().size(); });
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
