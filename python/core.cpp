// sortlast._core: the public C++ API (sortlast/sortlast.hpp) for Python. NumPy arrays go in
// without a copy when they are C-contiguous and of the format's type; mpi4py communicators
// arrive as their Fortran handles (comm.py2f()), turned back into an MPI_Comm here.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include "settings_table.hpp"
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
py::dtype channel_dtype(sl::PixelFormat format) { return py::dtype(std::string(sl::channel_type(format))); }

// Every pixel format as the library lists them: name -> (channels, NumPy dtype name).
py::dict formats() {
  py::dict table;
  for (sl::PixelFormat f : sl::pixel_formats())
    table[py::str(std::string(sl::format_name(f)))] = py::make_tuple(sl::channels(f), std::string(sl::channel_type(f)));
  return table;
}

// What `value` is, for a message: "a list", "an array of shape (16, 25, 4) and dtype float64".
std::string what_is(const py::handle& value) {
  if (!py::isinstance<py::array>(value)) {
    const std::string type = py::str(py::type::handle_of(value).attr("__name__"));
    const bool vowel = !type.empty() && std::string("aeiouAEIOU").find(type[0]) != std::string::npos;
    return std::string(vowel ? "an " : "a ") + type;
  }
  const auto a = py::reinterpret_borrow<py::array>(value);
  std::string shape = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) shape += (i ? ", " : "") + std::to_string(a.shape(i));
  shape += a.ndim() == 1 ? ",)" : ")";
  return "an array of shape " + shape + " and dtype " + std::string(py::str(a.dtype()));
}

using Settings = std::vector<std::pair<std::string, std::string>>;  // (name, text) of a table's rows

class PyCompositor {
 public:
  // A compositor on the communicator whose Fortran handle is `comm_f`; collective. A rank whose
  // arguments are unusable refuses it, so that every rank raises the same Error.
  // `options` are (name, text) of options_table()'s rows, as sortlast/_settings.py makes them.
  PyCompositor(std::int64_t comm_f, const py::object& width, const py::object& height, const std::string& format,
               const Settings& options)
      : compositor_(make(MPI_Comm_f2c(static_cast<MPI_Fint>(comm_f)), width, height, format, options)) {}

  // Takes this rank's part in making a compositor with the others while refusing it for `reason`.
  [[noreturn]] static void refuse_creation(std::int64_t comm_f, const std::string& reason) {
    sl::Compositor::refuse_creation(MPI_Comm_f2c(static_cast<MPI_Fint>(comm_f)), reason);
  }

  // Composites `image` (H, W, C) collectively; returns the result as a new array on `root`, None
  // elsewhere; or, kept distributed, (piece, region) on every rank. An image, order, root or
  // keep_distributed that this rank cannot use is refused on every rank alike.
  py::object composite(const py::object& image, const py::object& order, const py::object& root_object,
                       const py::object& keep_object) {
    const sl::PixelFormat format = compositor_.format();
    const int channels = sl::channels(format);
    const py::dtype dtype = channel_dtype(format);
    const std::string wanted = "composite() takes a NumPy array of shape (" + std::to_string(compositor_.height()) +
                               ", " + std::to_string(compositor_.width()) + ", " + std::to_string(channels) +
                               ") and dtype " + std::string(py::str(dtype)) + " (" +
                               std::string(sl::format_name(format)) + " images), got ";
    std::string problem;
    if (!py::isinstance<py::array>(image)) {
      problem = wanted + what_is(image);
    } else {
      const auto a = py::reinterpret_borrow<py::array>(image);
      if (a.ndim() != 3 || a.shape(0) != compositor_.height() || a.shape(1) != compositor_.width() ||
          a.shape(2) != channels || !a.dtype().is(dtype))
        problem = wanted + what_is(image);
    }
    std::vector<int> ranks;
    int root = 0;
    try {
      if (!order.is_none()) ranks = order.cast<std::vector<int>>();
    } catch (const py::cast_error&) {
      if (problem.empty()) problem = "the order must be a sequence of ranks (ints) or None, got " + what_is(order);
    }
    try {
      root = root_object.cast<int>();
    } catch (const py::cast_error&) {
      if (problem.empty()) problem = "the root must be a rank (an int), got " + what_is(root_object);
    }
    bool keep = false;
    if (py::isinstance<py::bool_>(keep_object)) keep = keep_object.cast<bool>();
    else if (problem.empty()) problem = "keep_distributed must be True or False, got " + what_is(keep_object);
    if (!problem.empty()) {
      py::gil_scoped_release unlocked;
      compositor_.refuse(problem);
    }
    // A C-contiguous array is read where it is; any other is copied once into a contiguous one.
    auto pixels = py::reinterpret_borrow<py::array>(image);
    input_copied_ = !(pixels.flags() & py::array::c_style);
    if (input_copied_) pixels = py::array::ensure(pixels, py::array::c_style);
    sl::Frame frame;
    {
      py::gil_scoped_release unlocked;
      frame = compositor_.composite(pixels.data(), ranks, {root, keep});
    }
    if (keep) return distributed(frame, dtype, channels);
    if (compositor_.rank() != root) return py::none();
    py::array out(dtype, std::vector<py::ssize_t>{compositor_.height(), compositor_.width(), channels});
    if (!frame.pixels.empty()) std::memcpy(out.mutable_data(), frame.pixels.data(), frame.pixels.size());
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
    d["t_frame"] = s.t_frame;
    d["m_max"] = s.m_max;
    d["bytes_sent"] = s.bytes_sent;
    d["stages"] = s.stages;
    d["rank_bytes_sent"] = s.rank_bytes_sent;
    d["rank_bytes_received"] = s.rank_bytes_received;
    d["rank_t_comp"] = s.rank_t_comp;
    d["rank_t_comm"] = s.rank_t_comm;
    d["rank_t_encode"] = s.rank_t_encode;
    d["rank_t_composite"] = s.rank_t_composite;
    d["rank_t_gather"] = s.rank_t_gather;
    d["rank_t_frame"] = s.rank_t_frame;
    d["input_copied"] = input_copied_;
    return d;
  }

  const sl::Compositor& get() const { return compositor_; }

 private:
  // (piece, region) of a frame kept distributed: the pixels of the region's rectangle as a new
  // (y1 - y0, x1 - x0, C) array, those outside this rank's piece (stride > 1) zero, and the
  // region as a dict of x0, y0, x1, y1, phase, stride, rows.
  static py::tuple distributed(const sl::Frame& frame, const py::dtype& dtype, int channels) {
    const sl::Region& r = frame.region;
    const py::ssize_t rows = r.y1 - r.y0, columns = r.x1 - r.x0;
    py::array piece(dtype, std::vector<py::ssize_t>{rows, columns, channels});
    const std::size_t pixel = static_cast<std::size_t>(dtype.itemsize()) * static_cast<std::size_t>(channels);
    auto* out = static_cast<std::byte*>(piece.mutable_data());
    std::memset(out, 0, static_cast<std::size_t>(rows * columns) * pixel);
    for (std::int64_t y = r.y0; y < r.y1; ++y) {
      const std::byte* row = frame.pixels.data() + static_cast<std::size_t>(y * frame.width) * pixel;
      std::byte* to = out + static_cast<std::size_t>((y - r.y0) * columns) * pixel;
      if (r.stride == 1 || (r.rows && y % r.stride == r.phase)) {
        std::memcpy(to, row + static_cast<std::size_t>(r.x0) * pixel, static_cast<std::size_t>(columns) * pixel);
        continue;
      }
      if (r.rows) continue;
      for (std::int64_t x = r.x0; x < r.x1; ++x)
        if ((y * frame.width + x) % r.stride == r.phase)
          std::memcpy(to + static_cast<std::size_t>(x - r.x0) * pixel, row + static_cast<std::size_t>(x) * pixel, pixel);
    }
    py::dict region;
    region["x0"] = r.x0;
    region["y0"] = r.y0;
    region["x1"] = r.x1;
    region["y1"] = r.y1;
    region["phase"] = r.phase;
    region["stride"] = r.stride;
    region["rows"] = r.rows;
    return py::make_tuple(std::move(piece), std::move(region));
  }

  static sl::Compositor make(MPI_Comm comm, const py::object& width, const py::object& height,
                             const std::string& format, const Settings& texts) {
    std::int64_t w = 0, h = 0;
    try {
      w = width.cast<std::int64_t>();
      h = height.cast<std::int64_t>();
    } catch (const py::cast_error&) {
      sl::Compositor::refuse_creation(comm, "the width and height must be ints, got " + what_is(width) + " and " +
                                                what_is(height));
    }
    sl::PixelFormat f{};
    sl::Options options;
    try {
      f = sl::parse_pixel_format(format);
      for (const auto& [name, text] : texts) sl::set_option(options, name, text);
    } catch (const sl::Error& e) {
      sl::Compositor::refuse_creation(comm, e.what());
    }
    return sl::Compositor(comm, w, h, f, std::move(options));
  }

  sl::Compositor compositor_;
  bool input_copied_ = false;
};

}  // namespace

PYBIND11_MODULE(_core, m) {
  m.doc() = "sortlast's compositing library (use the sortlast package, not this module)";
  py::register_exception<sl::Error>(m, "Error", PyExc_ValueError);
  m.def("options_table", [] { return sortlast_python::table_of(sl::options_table(), sl::option_choices); },
        "The compositing options' rows: name, type, help, compositing, per_frame, choices");
  m.def("formats", &formats, "Every pixel format: name -> (channels, NumPy dtype name)");
  py::class_<PyCompositor>(m, "Compositor")
      .def(py::init<std::int64_t, const py::object&, const py::object&, const std::string&, const Settings&>(),
           py::arg("comm_f"), py::arg("width"), py::arg("height"), py::arg("format"), py::arg("options"))
      .def_static("refuse_creation", &PyCompositor::refuse_creation, py::arg("comm_f"), py::arg("reason"))
      .def("composite", &PyCompositor::composite, py::arg("image"), py::arg("order") = py::none(),
           py::arg("root") = 0, py::arg("keep_distributed") = false)
      .def_property_readonly("stats", &PyCompositor::stats)
      .def_property_readonly("width", [](const PyCompositor& c) { return c.get().width(); })
      .def_property_readonly("height", [](const PyCompositor& c) { return c.get().height(); })
      .def_property_readonly("format", [](const PyCompositor& c) { return std::string(sl::format_name(c.get().format())); })
      .def_property_readonly("method", [](const PyCompositor& c) { return c.get().method(); })
      .def_property_readonly("rank", [](const PyCompositor& c) { return c.get().rank(); })
      .def_property_readonly("size", [](const PyCompositor& c) { return c.get().size(); });
}
