// The public C++ API (include/sortlast/sortlast.hpp): a thin shell over the internal Compositor
// of composite/. It maps the public names onto the internal ones, turns every internal exception
// into api::Error, and composites the optional background behind the result.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>
#include <optional>
#include <type_traits>

#include "sortlast/comm/mpi_comm.hpp"
#include "sortlast/composite/compositor.hpp"
#include "sortlast/sortlast.hpp"

namespace sortlast::api {
namespace {

// The internal format of each public one (the two enums order their members differently).
sortlast::PixelFormat internal_format(PixelFormat format) {
  switch (format) {
    case PixelFormat::rgba32: return sortlast::PixelFormat::rgba32;
    case PixelFormat::ga64: return sortlast::PixelFormat::ga64;
    case PixelFormat::ga32: return sortlast::PixelFormat::ga32;
    case PixelFormat::rgba8: return sortlast::PixelFormat::rgba8;
    case PixelFormat::rgbaz32: return sortlast::PixelFormat::rgbaz32;
  }
  throw Error("unknown pixel format " + std::to_string(static_cast<int>(format)));
}

constexpr PixelFormat kFormats[] = {PixelFormat::rgba32, PixelFormat::ga64, PixelFormat::ga32, PixelFormat::rgba8,
                                     PixelFormat::rgbaz32};

// Runs `f`, turning any exception other than Error into an Error with the same message.
template <class F>
decltype(auto) translating(F&& f) {
  try {
    return f();
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw Error(e.what());
  }
}

Region public_region(const sortlast::Region& r) {
  return {r.rect.x0, r.rect.y0, r.rect.x1, r.rect.y1, r.phase, r.stride};
}

// One background value in the pixel's channel type: 0..1 as is for floats, scaled to 0..255 and
// rounded for 8-bit channels.
template <class T>
T background_channel(double value) {
  if constexpr (std::is_floating_point_v<T>) return static_cast<T>(value);
  else return static_cast<T>(std::lround(std::clamp(value, 0.0, 1.0) * 255.0));
}

}  // namespace

int channels(PixelFormat format) { return format_channels(internal_format(format)); }
std::size_t pixel_bytes(PixelFormat format) { return format_bytes(internal_format(format)); }
std::string_view format_name(PixelFormat format) { return sortlast::format_name(internal_format(format)); }

PixelFormat parse_pixel_format(std::string_view name) {
  for (PixelFormat f : kFormats)
    if (format_name(f) == name) return f;
  throw Error("unknown pixel format '" + std::string(name) + "' (expected rgba32, ga64, ga32, rgba8 or rgbaz32)");
}

// The format-independent face of a compositor; Typed<P> is the one for pixels P.
class Compositor::Impl {
 public:
  Impl(std::unique_ptr<Communicator> comm, std::int64_t width, std::int64_t height, PixelFormat format)
      : comm_(std::move(comm)), width_(width), height_(height), format_(format) {}
  virtual ~Impl() = default;
  virtual Frame composite(const void* pixels, std::span<const int> order, Target target) = 0;
  virtual std::string method() const = 0;

  Communicator& comm() { return *comm_; }
  std::int64_t width() const { return width_; }
  std::int64_t height() const { return height_; }
  PixelFormat format() const { return format_; }
  const Stats& stats() const { return stats_; }

 protected:
  std::unique_ptr<Communicator> comm_;
  std::int64_t width_, height_;
  PixelFormat format_;
  Stats stats_;
};

namespace {

template <class P>
class Typed final : public Compositor::Impl {
 public:
  Typed(std::unique_ptr<Communicator> comm, std::int64_t width, std::int64_t height, PixelFormat format,
        const Options& options)
      : Impl(std::move(comm), width, height, format),
        compositor_(*comm_, width, height, internal_options(options)),
        method_(method_name(parse_method(options.method))) {
    if constexpr (operator_of<P> == Operator::depth) {
      if (!options.background.empty())
        throw Error("a background colour composites behind with \"over\"; rgbaz32 pixels are composited by depth");
      with_background_.resize(static_cast<std::size_t>(width * height));  // the marked result
    } else if (!options.background.empty()) {
      if (options.background.size() != static_cast<std::size_t>(P::channels))
        throw Error("background has " + std::to_string(options.background.size()) + " values but " +
                    std::string(api::format_name(format)) + " pixels have " + std::to_string(P::channels) +
                    " channels");
      P b;
      for (int c = 0; c < P::channels; ++c)
        b.c[c] = background_channel<typename P::channel_type>(options.background[static_cast<std::size_t>(c)]);
      background_ = b;
      with_background_.resize(static_cast<std::size_t>(width * height));
    }
  }

  std::string method() const override { return method_; }

  // The internal options: the method, and the operator the pixel type takes (depth for rgbaz32).
  static CompositeOptions internal_options(const Options& options) {
    CompositeOptions o{parse_method(options.method)};
    o.op = operator_of<P>;
    return o;
  }

  Frame composite(const void* pixels, std::span<const int> order, Target target) override {
    if (pixels == nullptr && width_ * height_ > 0) throw Error("the pixels to composite are a null pointer");
    const std::span<const P> mine(static_cast<const P*>(pixels), static_cast<std::size_t>(width_ * height_));
    const CompositeFrame<P>& frame = compositor_.composite(mine, order, FrameTarget{target.root, target.keep_distributed});
    record_stats(frame);
    const bool whole = !frame.image.empty();
    if (!whole && !target.keep_distributed) return Frame{{}, {}, width_, height_};
    const sortlast::Region region = whole ? whole_image(width_, height_) : frame.piece;
    std::span<const P> result = whole ? frame.image : frame.pixels;
    if constexpr (operator_of<P> == Operator::depth) result = marked(result, region);
    else if (background_) result = behind(result, region);
    return Frame{std::as_bytes(result), public_region(region), width_, height_};
  }

 private:
  // `pixels` with the background composited behind those of `region`, in this compositor's own
  // buffer (made once, at construction).
  std::span<const P> behind(std::span<const P> pixels, const sortlast::Region& region) {
    const P b = *background_;
    for_each_span(region, region.rect, width_, [&](const Span& s) {
      for (std::int64_t i = 0; i < s.count; ++i) {
        const auto at = static_cast<std::size_t>(s.start + i * s.step);
        with_background_[at] = over(pixels[at], b);
      }
    });
    return with_background_;
  }

  // `pixels` of `region` with their blank ones shown as the background depth (0, 0, 0, 0, +inf),
  // in this compositor's own buffer (the compositor keeps blank pixels as all-zero bytes).
  std::span<const P> marked(std::span<const P> pixels, const sortlast::Region& region) {
    for_each_span(region, region.rect, width_, [&](const Span& s) {
      for (std::int64_t i = 0; i < s.count; ++i) {
        const auto at = static_cast<std::size_t>(s.start + i * s.step);
        with_background_[at] = pixels[at];
        mark_background(&with_background_[at], 1);
      }
    });
    return with_background_;
  }

  void record_stats(const CompositeFrame<P>& frame) {
    Stats s;
    s.t_comp = frame.summary.t_comp;
    s.t_comm = frame.summary.t_comm;
    s.t_total = frame.summary.t_total;
    s.t_gather = frame.summary.t_gather;
    s.t_frame = frame.summary.t_frame;
    s.m_max = frame.summary.m_max;
    s.bytes_sent = frame.summary.bytes_sent;
    s.stages = static_cast<int>(frame.stats.stages.size());
    s.rank_bytes_sent = frame.stats.bytes_sent();
    s.rank_bytes_received = frame.stats.bytes_received();
    s.rank_t_comp = frame.stats.t_comp();
    s.rank_t_comm = frame.stats.t_comm();
    stats_ = s;
  }

  sortlast::Compositor<P> compositor_;
  std::string method_;
  std::optional<P> background_;
  PixelBuffer<P> with_background_;
};

}  // namespace

Compositor::Compositor(MPI_Comm comm, std::int64_t width, std::int64_t height, PixelFormat format, Options options) {
  translating([&] {
    if (width < 0 || height < 0)
      throw Error("image size " + std::to_string(width) + "x" + std::to_string(height) + " is negative");
    std::unique_ptr<Communicator> c = make_communicator(comm);
    // One case per public format (the hook for a new one, such as depth's rgbaz32: its case here,
    // in internal_format and in the C and Python tables).
    switch (format) {
      case PixelFormat::rgba32: impl_ = std::make_unique<Typed<RGBA32>>(std::move(c), width, height, format, options); break;
      case PixelFormat::ga64: impl_ = std::make_unique<Typed<GA64>>(std::move(c), width, height, format, options); break;
      case PixelFormat::ga32: impl_ = std::make_unique<Typed<GA32>>(std::move(c), width, height, format, options); break;
      case PixelFormat::rgba8: impl_ = std::make_unique<Typed<RGBA8>>(std::move(c), width, height, format, options); break;
      case PixelFormat::rgbaz32: impl_ = std::make_unique<Typed<RGBAZ32>>(std::move(c), width, height, format, options); break;
      default: throw Error("unknown pixel format " + std::to_string(static_cast<int>(format)));
    }
  });
}

Compositor::~Compositor() = default;
Compositor::Compositor(Compositor&&) noexcept = default;
Compositor& Compositor::operator=(Compositor&&) noexcept = default;

Frame Compositor::composite(const void* pixels, std::span<const int> order, Target target) {
  return translating([&] { return impl_->composite(pixels, order, target); });
}

namespace {

// The channel type of each format, for the typed overloads' checks.
template <class T>
bool holds(PixelFormat format) {
  if constexpr (std::is_same_v<T, float>)
    return format == PixelFormat::rgba32 || format == PixelFormat::ga32 || format == PixelFormat::rgbaz32;
  else if constexpr (std::is_same_v<T, double>) return format == PixelFormat::ga64;
  else return format == PixelFormat::rgba8;
}

template <class T>
void check_channels(const Compositor& c, std::span<const T> pixels, const char* type) {
  if (!holds<T>(c.format()))
    throw Error(std::string("pixels of ") + type + " given to a compositor of " + std::string(format_name(c.format())) +
                " pixels");
  const auto expected = static_cast<std::size_t>(c.width() * c.height() * channels(c.format()));
  if (pixels.size() != expected)
    throw Error("the image has " + std::to_string(pixels.size()) + " values but a " + std::to_string(c.width()) + "x" +
                std::to_string(c.height()) + " " + std::string(format_name(c.format())) + " image has " +
                std::to_string(expected));
}

}  // namespace

Frame Compositor::composite(std::span<const float> pixels, std::span<const int> order, Target target) {
  check_channels(*this, pixels, "float");
  return composite(static_cast<const void*>(pixels.data()), order, target);
}
Frame Compositor::composite(std::span<const double> pixels, std::span<const int> order, Target target) {
  check_channels(*this, pixels, "double");
  return composite(static_cast<const void*>(pixels.data()), order, target);
}
Frame Compositor::composite(std::span<const std::uint8_t> pixels, std::span<const int> order, Target target) {
  check_channels(*this, pixels, "uint8_t");
  return composite(static_cast<const void*>(pixels.data()), order, target);
}

const Stats& Compositor::stats() const { return impl_->stats(); }
int Compositor::rank() const { return impl_->comm().rank(); }
int Compositor::size() const { return impl_->comm().size(); }
std::int64_t Compositor::width() const { return impl_->width(); }
std::int64_t Compositor::height() const { return impl_->height(); }
PixelFormat Compositor::format() const { return impl_->format(); }
std::string Compositor::method() const { return impl_->method(); }

}  // namespace sortlast::api
