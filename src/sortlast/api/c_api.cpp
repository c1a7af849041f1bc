// The public C API (include/sortlast/sortlast.h) over the C++ one: every call catches whatever
// the C++ side throws and turns it into a return code and a message.
#include <cstdio>
#include <cstring>
#include <exception>
#include <new>
#include <optional>
#include <string>

#include "sortlast/sortlast.h"
#include "sortlast/sortlast.hpp"

struct sl_compositor {
  sortlast::api::Compositor compositor;
  std::string error;
};

namespace {

// The C++ format of `format`, or none for a value that is no sl_format.
std::optional<sortlast::api::PixelFormat> from_c(sl_format format) {
  switch (format) {
    case SL_RGBA32: return sortlast::api::PixelFormat::rgba32;
    case SL_GA64: return sortlast::api::PixelFormat::ga64;
    case SL_GA32: return sortlast::api::PixelFormat::ga32;
    case SL_RGBA8: return sortlast::api::PixelFormat::rgba8;
    case SL_RGBAZ32: return sortlast::api::PixelFormat::rgbaz32;
  }
  return std::nullopt;
}

}  // namespace

extern "C" {

sl_compositor* sl_compositor_create(MPI_Comm comm, int width, int height, sl_format format, const char* method) {
  try {
    sortlast::api::Options options;
    if (method != nullptr) options.method = method;
    const std::optional<sortlast::api::PixelFormat> f = from_c(format);
    if (!f) sortlast::api::Compositor::refuse_creation(comm, "unknown sl_format " + std::to_string(static_cast<int>(format)));
    return new sl_compositor{sortlast::api::Compositor(comm, width, height, *f, options), {}};
  } catch (const std::exception& e) {
    std::fprintf(stderr, "sortlast: error: %s\n", e.what());
  } catch (...) {
    std::fprintf(stderr, "sortlast: error: unknown failure making a compositor\n");
  }
  return nullptr;
}

int sl_composite(sl_compositor* c, const void* pixels, const int* order, int root, void* out) {
  if (c == nullptr) return 1;
  try {
    c->error.clear();
    std::span<const int> ranks;
    if (order != nullptr) ranks = {order, static_cast<std::size_t>(c->compositor.size())};
    if (out == nullptr && root == c->compositor.rank() && c->compositor.width() * c->compositor.height() > 0)
      c->compositor.refuse("the output `out` of root rank " + std::to_string(root) + " is a null pointer");
    const sortlast::api::Frame frame = c->compositor.composite(pixels, ranks, {root, false});
    if (!frame.pixels.empty()) std::memcpy(out, frame.pixels.data(), frame.pixels.size());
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

const char* sl_error(const sl_compositor* c) { return c == nullptr ? "no compositor (it is NULL)" : c->error.c_str(); }

void sl_compositor_destroy(sl_compositor* c) { delete c; }

}  // extern "C"
