// sortlast._core: the public C++ API (sortlast/sortlast.hpp) for Python. NumPy arrays go in
// without a copy when they are C-contiguous and of the format's type; mpi4py communicators
// arrive as their Fortran handles (comm.py2f()), turned back into an MPI_Comm here.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <sortlast/sortlast.hpp>

#include <cstring>
#include <optional>
#include <string>
#include <vector>

namespace py = pybind11;
namespace sl = sortlast::api;

namespace {

// NumPy's dtype for the channels of `format`.
py::dtype channel_dtype(sl::PixelFormat format) {
  switch (format) {
    case sl::PixelFormat::rgba32:
    case sl::PixelFormat::rgbaz32:
    case sl::PixelFormat::ga32: return py::dtype::of<float>();
    case sl::PixelFormat::ga64: return py::dtype::of<double>();
    case sl::PixelFormat::rgba8: return py::dtype::of<std::uint8_t>();
  }
  throw sl::Error("unknown pixel format");
}

class PyCompositor {
 public:
  // A compositor on the communicator whose Fortran handle is `comm_f`; collective.
  PyCompositor(std::int64_t comm_f, std::int64_t width, std::int64_t height, const std::string& format,
               const std::string& method, std::optional<std::vector<double>> background)
      : compositor_(MPI_Comm_f2c(static_cast<MPI_Fint>(comm_f)), width, height, sl::parse_pixel_format(format),
                    sl::Options{method, background.value_or(std::vector<double>{})}) {}

  // Composites `image` (H, W, C) collectively; returns the result as a new array on `root`, None
  // elsewhere (or each rank's full-size buffer with only its piece valid, when kept distributed).
  py::object composite(const py::array& image, std::optional<std::vector<int>> order, int root) {
    const sl::PixelFormat format = compositor_.format();
    const int channels = sl::channels(format);
    if (image.ndim() != 3 || image.shape(0) != compositor_.height() || image.shape(1) != compositor_.width() ||
        image.shape(2) != channels)
      throw sl::Error("image has shape " + shape_of(image) + " but the compositor takes (" +
                      std::to_string(compositor_.height()) + ", " + std::to_string(compositor_.width()) + ", " +
                      std::to_string(channels) + ") " + std::string(sl::format_name(format)) + " images");
    if (!image.dtype().is(channel_dtype(format)))
      throw sl::Error("image has dtype " + std::string(py::str(image.dtype())) + " but " +
                      std::string(sl::format_name(format)) + " pixels are " +
                      std::string(py::str(channel_dtype(format))));
    // A C-contiguous array is read where it is; any other is copied once into a contiguous one.
    py::array pixels = image;
    input_copied_ = !(image.flags() & py::array::c_style);
    if (input_copied_) pixels = py::array::ensure(image, py::array::c_style);
    const std::vector<int> ranks = order.value_or(std::vector<int>{});
    sl::Frame frame;
    {
      py::gil_scoped_release unlocked;
      frame = compositor_.composite(pixels.data(), ranks, {root, false});
    }
    if (frame.pixels.empty()) return py::none();
    py::array out(channel_dtype(format), std::vector<py::ssize_t>{compositor_.height(), compositor_.width(), channels});
    std::memcpy(out.mutable_data(), frame.pixels.data(), frame.pixels.size());
    return std::move(out);
  }

  py::dict stats() const {
    const sl::Stats& s = compositor_.stats();
    py::dict d;
    d["method"] = compositor_.method();
    d["ranks"] = compositor_.size();
    d["t_comp"] = s.t_comp;
    d["t_comm"] = s.t_comm;
    d["t_total"] = s.t_total;
    d["t_gather"] = s.t_gather;
    d["m_max"] = s.m_max;
    d["bytes_sent"] = s.bytes_sent;
    d["stages"] = s.stages;
    d["rank_bytes_sent"] = s.rank_bytes_sent;
    d["rank_bytes_received"] = s.rank_bytes_received;
    d["rank_t_comp"] = s.rank_t_comp;
    d["rank_t_comm"] = s.rank_t_comm;
    d["input_copied"] = input_copied_;
    return d;
  }

  const sl::Compositor& get() const { return compositor_; }

 private:
  static std::string shape_of(const py::array& a) {
    std::string s = "(";
    for (py::ssize_t i = 0; i < a.ndim(); ++i) s += (i ? ", " : "") + std::to_string(a.shape(i));
    return s + (a.ndim() == 1 ? ",)" : ")");
  }

  sl::Compositor compositor_;
  bool input_copied_ = false;
};

}  // namespace

PYBIND11_MODULE(_core, m) {
  m.doc() = "sortlast's compositing library (use the sortlast package, not this module)";
  py::register_exception<sl::Error>(m, "Error", PyExc_ValueError);
  py::class_<PyCompositor>(m, "Compositor")
      .def(py::init<std::int64_t, std::int64_t, std::int64_t, const std::string&, const std::string&,
                    std::optional<std::vector<double>>>(),
           py::arg("comm_f"), py::arg("width"), py::arg("height"), py::arg("format"), py::arg("method"),
           py::arg("background") = py::none())
      .def("composite", &PyCompositor::composite, py::arg("image"), py::arg("order") = py::none(),
           py::arg("root") = 0)
      .def_property_readonly("stats", &PyCompositor::stats)
      .def_property_readonly("width", [](const PyCompositor& c) { return c.get().width(); })
      .def_property_readonly("height", [](const PyCompositor& c) { return c.get().height(); })
      .def_property_readonly("format", [](const PyCompositor& c) { return std::string(sl::format_name(c.get().format())); })
      .def_property_readonly("method", [](const PyCompositor& c) { return c.get().method(); })
      .def_property_readonly("rank", [](const PyCompositor& c) { return c.get().rank(); })
      .def_property_readonly("size", [](const PyCompositor& c) { return c.get().size(); });
}
