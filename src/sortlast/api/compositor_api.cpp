// The public C++ API (include/sortlast/sortlast.hpp): a thin shell over the internal Compositor
// of composite/. It maps the public names onto the internal ones, turns every internal exception
// into api::Error, and composites the optional background behind the result. Every collective
// call opens with the ranks' agreement (comm/agreement.hpp): a call that cannot go well on every
// rank fails on every rank, with one message, before any pixel is sent.
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <new>
#include <numeric>
#include <optional>
#include <type_traits>

#include "sortlast/api/translating.hpp"
#include "sortlast/comm/agreement.hpp"
#include "sortlast/comm/mpi_comm.hpp"
#include "sortlast/composite/compositor.hpp"
#include "sortlast/sortlast.hpp"

namespace sortlast::api {
namespace {

// The public enum is the library's table (image/pixel_format_table.hpp), value for value.
#define SORTLAST_SAME_FORMAT(name, Type)                                                              \
  static_assert(static_cast<int>(PixelFormat::name) == static_cast<int>(sortlast::PixelFormat::name), \
                "api::PixelFormat::" #name " differs from the pixel format table");
SORTLAST_PIXEL_FORMATS(SORTLAST_SAME_FORMAT)
#undef SORTLAST_SAME_FORMAT

#define SORTLAST_PUBLIC_FORMAT(name, Type) PixelFormat::name,
constexpr PixelFormat kFormats[] = {SORTLAST_PIXEL_FORMATS(SORTLAST_PUBLIC_FORMAT)};
#undef SORTLAST_PUBLIC_FORMAT

bool known_format(PixelFormat format) {
  return static_cast<int>(format) >= 0 && static_cast<int>(format) < kPixelFormatCount;
}

// The internal format of a public one; throws Error for a value that is no format.
sortlast::PixelFormat internal_format(PixelFormat format) {
  if (!known_format(format)) throw Error("unknown pixel format " + std::to_string(static_cast<int>(format)));
  return static_cast<sortlast::PixelFormat>(format);
}


Region public_region(const sortlast::Region& r) {
  return {r.rect.x0, r.rect.y0, r.rect.x1, r.rect.y1, r.phase, r.stride, r.rows};
}

// One background value in the pixel's channel type: 0..1 as is for floats, scaled to 0..255 and
// rounded for 8-bit channels.
template <class T>
T background_channel(double value) {
  if constexpr (std::is_floating_point_v<T>) return static_cast<T>(value);
  else return static_cast<T>(std::lround(std::clamp(value, 0.0, 1.0) * 255.0));
}

// "image of 100000 x 100000 rgba32 pixels needs 149 GiB", the start of every size refusal.
std::string size_text(std::int64_t width, std::int64_t height, std::string_view format, double bytes) {
  char gib[32];
  std::snprintf(gib, sizeof gib, "%.3g", bytes / double(std::int64_t{1} << 30));
  return "image of " + std::to_string(width) + " x " + std::to_string(height) + " " + std::string(format) +
         " pixels needs " + gib + " GiB";
}

// This machine's memory in bytes, or 0 when the system does not say.
double machine_memory() {
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGESIZE);
  return pages > 0 && page > 0 ? double(pages) * double(page) : 0.0;
}

// Why a width x height image of `pixel` bytes a pixel cannot be held here ("" when it can): its
// size must be non-negative, its bytes must fit in 63 bits and in this machine's memory. Checked
// before anything is allocated.
std::string size_problem(std::int64_t width, std::int64_t height, std::string_view format, std::size_t pixel) {
  if (width < 0 || height < 0)
    return "image size " + std::to_string(width) + "x" + std::to_string(height) + " is negative";
  const double bytes = double(width) * double(height) * double(pixel);
  constexpr std::int64_t most = std::numeric_limits<std::int64_t>::max();
  if (width > 0 && (height > most / width || width * height > most / static_cast<std::int64_t>(pixel)))
    return size_text(width, height, format, bytes) + ", more than 64-bit sizes can address";
  const double memory = machine_memory();
  if (memory > 0 && bytes > memory) {
    char gib[32];
    std::snprintf(gib, sizeof gib, "%.3g", memory / double(std::int64_t{1} << 30));
    return size_text(width, height, format, bytes) + ", more than the " + gib + " GiB of memory of this machine";
  }
  return {};
}

std::string describe_format(std::int64_t value) {
  for (PixelFormat f : kFormats)
    if (static_cast<std::int64_t>(f) == value) return std::string(format_name(f));
  return "format " + std::to_string(value);
}

std::string describe_distribution(std::int64_t kept) { return kept ? "kept distributed" : "gathered"; }

// The fields every rank must share when a compositor is made, with this rank's values (none on a
// rank that refuses to make it).
struct Creation {
  std::optional<std::int64_t> width, height, format, method;
};

std::array<AgreedField, 4> creation_fields(const Creation& c) {
  return {{{"the image width", c.width},
           {"the image height", c.height},
           {"the pixel format", c.format, describe_format},
           {"the method and options", c.method, nullptr, true}}};
}

// `name` in canonical form by `parse` and `print` (so that aliases agree), or as given when it
// does not parse (the rank then refuses, and its hash only has to differ).
template <class Parse, class Print>
std::string canonical(const std::string& name, Parse parse, Print print) {
  try {
    return std::string(print(parse(name)));
  } catch (const std::exception&) {
    return name;
  }
}

// The hash of a compositor's options: every row of options_table() as text (the method, the
// remainder and the wire format in canonical form, so that aliases agree). Each value ends in a
// zero byte, so that no two options hash alike by moving bytes between fields.
std::int64_t options_hash(const Options& options) {
  std::string text;
  for (const SettingInfo& info : options_table()) {
    std::string value = option_text(options, info.name);
    if (info.name == "method") value = canonical(value, parse_method, method_name);
    if (info.name == "remainder") value = canonical(value, parse_remainder, remainder_name);
    if (info.name == "wire") value = canonical(value, parse_wire_format, wire_format_name);
    text += value + '\0';
  }
  return agreement_hash(text);
}

// Throws the agreed Error on every rank when `fields` or the ranks' errors do not agree.
void agree(Communicator& comm, std::span<const AgreedField> fields, std::string_view error) {
  const std::string message = disagreement(comm, fields, error);
  if (!message.empty()) throw Error(message);
}

}  // namespace

int channels(PixelFormat format) { return format_channels(internal_format(format)); }
std::size_t pixel_bytes(PixelFormat format) { return format_bytes(internal_format(format)); }
std::string_view format_name(PixelFormat format) { return sortlast::format_name(internal_format(format)); }

PixelFormat parse_pixel_format(std::string_view name) {
  for (PixelFormat f : kFormats)
    if (format_name(f) == name) return f;
  throw Error("unknown pixel format '" + std::string(name) + "' (expected " + format_names() + ")");
}

std::span<const PixelFormat> pixel_formats() { return kFormats; }
std::string_view channel_type(PixelFormat format) { return channel_type_name(internal_format(format)); }

// The format-independent face of a compositor; Typed<P> is the one for pixels P. It is made on
// a communicator that it owns only once the ranks have agreed to it (adopt), so that a compositor
// refused on some ranks is never freed there alone.
class Compositor::Impl {
 public:
  Impl(Communicator& comm, std::int64_t width, std::int64_t height, PixelFormat format, std::int64_t options_hash)
      : comm_(&comm), width_(width), height_(height), format_(format), options_hash_(options_hash),
        seen_(static_cast<std::size_t>(comm.size())) {}
  virtual ~Impl() = default;
  // One frame, once the ranks have agreed to it.
  virtual Frame composite(const void* pixels, std::span<const int> order, Target target) = 0;
  virtual std::string method() const = 0;

  void adopt(std::unique_ptr<Communicator> comm) { owned_ = std::move(comm); }

  // The check that opens every frame: this rank's `pixels`, `order` and `target` (none on a rank
  // that refuses the frame with `error`) against every other rank's. Throws the agreed Error.
  void agree_on_frame(const void* pixels, std::span<const int> order, std::optional<Target> target,
                      std::string_view error) {
    std::string problem(error);
    std::optional<std::int64_t> root, kept, order_hash;
    if (target) {
      if (problem.empty()) problem = frame_problem(pixels, order, *target);
      root = target->root;
      kept = target->keep_distributed ? 1 : 0;
      order_hash = hash_of(order);
    }
    const Creation c{width_, height_, static_cast<std::int64_t>(format_), options_hash_};
    const std::array<AgreedField, 4> made = creation_fields(c);
    const std::array<AgreedField, 7> fields{{made[0], made[1], made[2], made[3],
                                             {"the root", root},
                                             {"where the result goes", kept, describe_distribution},
                                             {"the visibility order", order_hash, nullptr, true}}};
    agree(*comm_, fields, problem);
  }

  Communicator& comm() { return *comm_; }
  std::int64_t width() const { return width_; }
  std::int64_t height() const { return height_; }
  PixelFormat format() const { return format_; }
  const Stats& stats() const { return stats_; }

 protected:
  Communicator* comm_;
  std::int64_t width_, height_;
  PixelFormat format_;
  Stats stats_;

 private:
  // Why this rank cannot composite `pixels` in `order` to `target` ("" when it can), without
  // allocating.
  std::string frame_problem(const void* pixels, std::span<const int> order, Target target) {
    const int ranks = comm_->size();
    if (pixels == nullptr && width_ * height_ > 0) return "the pixels to composite are a null pointer";
    if (target.root < 0 || target.root >= ranks)
      return "root " + std::to_string(target.root) + " is not a rank of " + std::to_string(ranks);
    if (order.empty()) return {};
    if (order.size() != seen_.size())
      return "visibility order lists " + std::to_string(order.size()) + " ranks but there are " + std::to_string(ranks);
    std::fill(seen_.begin(), seen_.end(), false);
    for (std::size_t j = 0; j < order.size(); ++j) {
      const int r = order[j];
      if (r < 0 || r >= ranks || seen_[static_cast<std::size_t>(r)])
        return "visibility order is not a permutation of the ranks (at entry " + std::to_string(j) + ": " +
               std::to_string(r) + ")";
      seen_[static_cast<std::size_t>(r)] = true;
    }
    return {};
  }

  // The hash of `order` as the ranks front to back (empty: rank order, so that it agrees with an
  // explicit 0, 1, ..., P-1).
  std::int64_t hash_of(std::span<const int> order) const {
    std::int64_t h = agreement_hash({}, static_cast<std::int64_t>(order.empty() ? seen_.size() : order.size()));
    for (std::size_t j = 0; j < (order.empty() ? seen_.size() : order.size()); ++j) {
      const int r = order.empty() ? static_cast<int>(j) : order[j];
      h = agreement_hash(std::string_view(reinterpret_cast<const char*>(&r), sizeof r), h);
    }
    return h;
  }

  std::int64_t options_hash_;
  std::vector<bool> seen_;  // scratch of the order check, one per rank
  std::unique_ptr<Communicator> owned_;
};

namespace {

template <class P>
class Typed final : public Compositor::Impl {
 public:
  Typed(Communicator& comm, std::int64_t width, std::int64_t height, PixelFormat format, const Options& options)
      : Impl(comm, width, height, format, options_hash(options)),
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

  // The internal options: the method, remainder, radix and wire format, and the operator the
  // pixel type takes (depth for rgbaz32). Throws for an unknown name or a radix without radixk.
  static CompositeOptions internal_options(const Options& options) {
    CompositeOptions o = compositing_options(options);
    o.op = operator_of<P>;
    return o;
  }

  Frame composite(const void* pixels, std::span<const int> order, Target target) override {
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
    s.rank_t_encode = frame.stats.t_encode();
    s.rank_t_composite = frame.stats.t_composite();
    s.rank_t_gather = frame.stats.t_gather;
    s.rank_t_frame = frame.stats.t_frame;
    stats_ = s;
  }

  sortlast::Compositor<P> compositor_;
  std::string method_;
  std::optional<P> background_;
  PixelBuffer<P> with_background_;
};

}  // namespace

namespace {

// This rank's compositor for `format`, or why it cannot be made: a bad size or method, or no
// memory for its buffers.
std::unique_ptr<Compositor::Impl> make_typed(Communicator& c, std::int64_t width, std::int64_t height,
                                             PixelFormat format, const Options& options, std::string& error) {
  if (!known_format(format)) {
    error = "unknown pixel format " + std::to_string(static_cast<int>(format));
    return nullptr;
  }
  const std::string_view name = format_name(format);
  error = size_problem(width, height, name, pixel_bytes(format));
  if (!error.empty()) return nullptr;
  try {
    if (options.rounding == "down") {
      if (format != PixelFormat::rgba8)
        throw Error("rounding \"down\" is for rgba8 pixels; " + std::string(name) + " pixels round to nearest");
      return std::make_unique<Typed<RGBA8Floor>>(c, width, height, format, options);
    }
    if (options.rounding != "nearest")
      throw Error("unknown rounding '" + options.rounding + "' (expected nearest or down)");
    return visit_format(internal_format(format), [&](auto pixel) -> std::unique_ptr<Compositor::Impl> {
      return std::make_unique<Typed<decltype(pixel)>>(c, width, height, format, options);
    });
  } catch (const std::bad_alloc&) {
    error = size_text(width, height, name, double(width) * double(height) * double(pixel_bytes(format))) +
            " and more for the compositor's buffers, which this rank could not allocate";
  } catch (const std::exception& e) {
    error = e.what();
  }
  return nullptr;
}

}  // namespace

Compositor::Compositor(MPI_Comm comm, std::int64_t width, std::int64_t height, PixelFormat format, Options options) {
  std::unique_ptr<Communicator> c = translating([&] { return make_communicator(comm); });
  std::string error;
  std::unique_ptr<Impl> impl = make_typed(*c, width, height, format, options, error);
  const Creation mine{width, height, static_cast<std::int64_t>(format), options_hash(options)};
  agree(*c, creation_fields(mine), error);
  impl->adopt(std::move(c));
  impl_ = std::move(impl);
}

void Compositor::refuse_creation(MPI_Comm comm, std::string_view reason) {
  std::unique_ptr<Communicator> c = translating([&] { return make_communicator(comm); });
  agree(*c, creation_fields({}), reason.empty() ? "a rank refused to make the compositor" : reason);
  throw Error(std::string(reason));  // not reached: agree() throws on a refusing rank
}

Compositor::~Compositor() = default;
Compositor::Compositor(Compositor&&) noexcept = default;
Compositor& Compositor::operator=(Compositor&&) noexcept = default;

Frame Compositor::composite(const void* pixels, std::span<const int> order, Target target) {
  return composite_checked(pixels, order, target, {});
}

void Compositor::refuse(std::string_view reason) {
  impl_->agree_on_frame(nullptr, {}, std::nullopt, reason.empty() ? "a rank refused the frame" : reason);
  throw Error(std::string(reason));  // not reached: agree() throws on a refusing rank
}

namespace {

// Whether T is the channel type of `format`, for the typed overloads' checks.
template <class T>
bool holds(PixelFormat format) {
  return visit_format(internal_format(format),
                      [](auto pixel) { return std::is_same_v<typename decltype(pixel)::channel_type, T>; });
}

// Why `pixels` are not an image of `c` ("" when they are).
template <class T>
std::string channels_problem(const Compositor& c, std::span<const T> pixels, const char* type) {
  if (!holds<T>(c.format()))
    return std::string("pixels of ") + type + " given to a compositor of " + std::string(format_name(c.format())) +
           " pixels";
  const auto expected = static_cast<std::size_t>(c.width() * c.height() * channels(c.format()));
  if (pixels.size() != expected)
    return "the image has " + std::to_string(pixels.size()) + " values but a " + std::to_string(c.width()) + "x" +
           std::to_string(c.height()) + " " + std::string(format_name(c.format())) + " image has " +
           std::to_string(expected);
  return {};
}

}  // namespace

Frame Compositor::composite_checked(const void* pixels, std::span<const int> order, Target target,
                                    std::string_view problem) {
  impl_->agree_on_frame(pixels, order, target, problem);
  return translating([&] { return impl_->composite(pixels, order, target); });
}

Frame Compositor::composite(std::span<const float> pixels, std::span<const int> order, Target target) {
  return composite_checked(pixels.data(), order, target, channels_problem(*this, pixels, "float"));
}
Frame Compositor::composite(std::span<const double> pixels, std::span<const int> order, Target target) {
  return composite_checked(pixels.data(), order, target, channels_problem(*this, pixels, "double"));
}
Frame Compositor::composite(std::span<const std::uint8_t> pixels, std::span<const int> order, Target target) {
  return composite_checked(pixels.data(), order, target, channels_problem(*this, pixels, "uint8_t"));
}

const Stats& Compositor::stats() const { return impl_->stats(); }
int Compositor::rank() const { return impl_->comm().rank(); }
int Compositor::size() const { return impl_->comm().size(); }
std::int64_t Compositor::width() const { return impl_->width(); }
std::int64_t Compositor::height() const { return impl_->height(); }
PixelFormat Compositor::format() const { return impl_->format(); }
std::string Compositor::method() const { return impl_->method(); }

}  // namespace sortlast::api
