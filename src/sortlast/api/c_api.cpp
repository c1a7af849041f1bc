// The public C API (include/sortlast/sortlast.h) over the C++ one: every call catches whatever
// the C++ side throws and turns it into a return code and a message.
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <exception>
#include <new>
#include <optional>
#include <string>

#include "sortlast/api/c_options.hpp"
#include "sortlast/image/pixel_format_table.hpp"
#include "sortlast/sortlast.h"
#include "sortlast/sortlast.hpp"

struct sl_compositor {
  sortlast::api::Compositor compositor;
  std::string error;
};


namespace {

// sl_format is the pixel format table (image/pixel_format_table.hpp), value for value.
#define SORTLAST_SAME_C_FORMAT(name, Type)                                                     \
  static_assert(static_cast<int>(SL_##Type) == static_cast<int>(sortlast::api::PixelFormat::name), \
                "SL_" #Type " differs from the pixel format table");
SORTLAST_PIXEL_FORMATS(SORTLAST_SAME_C_FORMAT)
#undef SORTLAST_SAME_C_FORMAT

#define SORTLAST_ONE_C_FORMAT(name, Type) +1
constexpr int kFormatCount = 0 SORTLAST_PIXEL_FORMATS(SORTLAST_ONE_C_FORMAT);
#undef SORTLAST_ONE_C_FORMAT

// The C++ format of `format`, or none for a value that is no sl_format.
std::optional<sortlast::api::PixelFormat> from_c(sl_format format) {
  const int value = static_cast<int>(format);
  if (value < 0 || value >= kFormatCount) return std::nullopt;
  return static_cast<sortlast::api::PixelFormat>(value);
}

// Records `problem` on `o` (the first one is kept) and returns the setters' failure code.
int refuse_option(sl_options* o, const std::string& problem) {
  if (o != nullptr && o->problem.empty()) o->problem = problem;
  return 1;
}

// Sets one text option of `o` to `value`, refusing NULL (`name` is the setter's name).
int set_text(sl_options* o, std::string sortlast::api::Options::*field, const char* value, const char* name) {
  if (o == nullptr) return 1;
  if (value == nullptr) return refuse_option(o, std::string(name) + " was given a NULL string");
  try {
    o->options.*field = value;
  } catch (const std::bad_alloc&) {
    return refuse_option(o, std::string(name) + " ran out of memory");
  }
  return 0;
}

// Sets a list option of `o` to `count` values from `values`, refusing NULL and negative counts.
template <class T>
int set_list(sl_options* o, std::vector<T> sortlast::api::Options::*field, const T* values, int count,
             const char* name) {
  if (o == nullptr) return 1;
  if (count < 0) return refuse_option(o, std::string(name) + " was given a negative count " + std::to_string(count));
  if (values == nullptr && count > 0)
    return refuse_option(o, std::string(name) + " was given NULL values and a count of " + std::to_string(count));
  try {
    (o->options.*field).assign(values, values + count);
  } catch (const std::bad_alloc&) {
    return refuse_option(o, std::string(name) + " ran out of memory");
  }
  return 0;
}

// Runs `call` on `c`, turning every exception into c->error and a non-zero return.
template <class F>
int guarded(sl_compositor* c, F&& call) {
  if (c == nullptr) return 1;
  try {
    c->error.clear();
    call();
    return 0;
  } catch (const std::bad_alloc&) {
    c->error = "out of memory";
  } catch (const std::exception& e) {
    c->error = e.what();
  } catch (...) {
    c->error = "unknown failure while compositing";
  }
  return 1;
}

std::span<const int> ranks_of(const sl_compositor* c, const int* order) {
  if (order == nullptr) return {};
  return {order, static_cast<std::size_t>(c->compositor.size())};
}

}  // namespace

extern "C" {

sl_options* sl_options_create(void) { return new (std::nothrow) sl_options{}; }

void sl_options_destroy(sl_options* options) { delete options; }

int sl_options_set_method(sl_options* o, const char* method) {
  return set_text(o, &sortlast::api::Options::method, method, "sl_options_set_method");
}
int sl_options_set_remainder(sl_options* o, const char* remainder) {
  return set_text(o, &sortlast::api::Options::remainder, remainder, "sl_options_set_remainder");
}
int sl_options_set_wire(sl_options* o, const char* wire) {
  return set_text(o, &sortlast::api::Options::wire, wire, "sl_options_set_wire");
}
int sl_options_set_rounding(sl_options* o, const char* rounding) {
  return set_text(o, &sortlast::api::Options::rounding, rounding, "sl_options_set_rounding");
}
int sl_options_set_background(sl_options* o, const double* values, int count) {
  return set_list(o, &sortlast::api::Options::background, values, count, "sl_options_set_background");
}
int sl_options_set_radix(sl_options* o, const int* radix, int rounds) {
  return set_list(o, &sortlast::api::Options::radix, radix, rounds, "sl_options_set_radix");
}

int sl_options_set(sl_options* o, const char* name, const char* value) {
  if (o == nullptr) return 1;
  if (name == nullptr || value == nullptr) return refuse_option(o, "sl_options_set was given a NULL string");
  try {
    sortlast::api::set_option(o->options, name, value);
  } catch (const std::bad_alloc&) {
    return refuse_option(o, "sl_options_set ran out of memory");
  } catch (const std::exception& e) {
    return refuse_option(o, e.what());
  }
  return 0;
}

sl_compositor* sl_compositor_create_with(MPI_Comm comm, int width, int height, sl_format format,
                                         const sl_options* options) {
  try {
    const sl_options defaults{};
    const sl_options& o = options != nullptr ? *options : defaults;
    if (!o.problem.empty()) sortlast::api::Compositor::refuse_creation(comm, o.problem);
    const std::optional<sortlast::api::PixelFormat> f = from_c(format);
    if (!f) sortlast::api::Compositor::refuse_creation(comm, "unknown sl_format " + std::to_string(static_cast<int>(format)));
    return new sl_compositor{sortlast::api::Compositor(comm, width, height, *f, o.options), {}};
  } catch (const std::exception& e) {
    std::fprintf(stderr, "sortlast: error: %s\n", e.what());
  } catch (...) {
    std::fprintf(stderr, "sortlast: error: unknown failure making a compositor\n");
  }
  return nullptr;
}

sl_compositor* sl_compositor_create(MPI_Comm comm, int width, int height, sl_format format, const char* method) {
  sl_options options{};
  if (method != nullptr) {
    try {
      options.options.method = method;
    } catch (const std::bad_alloc&) {
      options.problem = "out of memory for the method name";
    }
  }
  return sl_compositor_create_with(comm, width, height, format, &options);
}

int sl_composite(sl_compositor* c, const void* pixels, const int* order, int root, void* out) {
  return guarded(c, [&] {
    if (out == nullptr && root == c->compositor.rank() && c->compositor.width() * c->compositor.height() > 0)
      c->compositor.refuse("the output `out` of root rank " + std::to_string(root) + " is a null pointer");
    const sortlast::api::Frame frame = c->compositor.composite(pixels, ranks_of(c, order), {root, false});
    if (!frame.pixels.empty()) std::memcpy(out, frame.pixels.data(), frame.pixels.size());
  });
}

int sl_composite_distributed(sl_compositor* c, const void* pixels, const int* order, const void** piece,
                             sl_region* region) {
  return guarded(c, [&] {
    if (piece == nullptr || region == nullptr)
      c->compositor.refuse(std::string("sl_composite_distributed was given a NULL ") +
                           (piece == nullptr ? "`piece`" : "`region`"));
    const sortlast::api::Frame frame = c->compositor.composite(pixels, ranks_of(c, order), {0, true});
    *piece = frame.pixels.data();
    const sortlast::api::Region& r = frame.region;
    *region = sl_region{r.x0, r.y0, r.x1, r.y1, r.phase, r.stride, r.rows ? 1 : 0};
  });
}

int sl_get_stats(const sl_compositor* c, sl_stats* stats, size_t stats_size) {
  if (c == nullptr || stats == nullptr) return 1;
  const sortlast::api::Stats& s = c->compositor.stats();
  const sl_stats all{s.t_comp,          s.t_comm,
                     s.t_total,         s.t_gather,
                     s.t_frame,         s.m_max,
                     s.bytes_sent,      s.stages,
                     s.rank_bytes_sent, s.rank_bytes_received,
                     s.rank_t_comp,     s.rank_t_comm,
                     s.rank_t_encode,   s.rank_t_composite,
                     s.rank_t_gather,   s.rank_t_frame};
  std::memcpy(stats, &all, std::min(stats_size, sizeof all));
  return 0;
}

const char* sl_error(const sl_compositor* c) { return c == nullptr ? "no compositor (it is NULL)" : c->error.c_str(); }

void sl_compositor_destroy(sl_compositor* c) { delete c; }

}  // extern "C"
