// The C rendering API (the sl_renderer_* functions of include/sortlast/sortlast.h) over the C++
// Renderer of sortlast/render.hpp: every call catches whatever the C++ side throws and turns it
// into a return code and a message.
#include <cstdio>
#include <cstring>
#include <exception>
#include <new>
#include <string>

#include "sortlast/api/c_options.hpp"
#include "sortlast/render.hpp"
#include "sortlast/sortlast.h"

struct sl_renderer {
  sortlast::api::Renderer renderer;
  std::string error;
};

namespace {

namespace sl = sortlast::api;

// sl_voxel_type is the public list of voxel types (render.hpp's voxel_types), value for value.
static_assert(SL_UINT8 == static_cast<int>(sl::VoxelType::uint8) && SL_INT8 == static_cast<int>(sl::VoxelType::int8) &&
              SL_UINT16 == static_cast<int>(sl::VoxelType::uint16) &&
              SL_INT16 == static_cast<int>(sl::VoxelType::int16) &&
              SL_FLOAT32 == static_cast<int>(sl::VoxelType::float32));

// Any other value is left to the Renderer, which refuses it on every rank alike.
sl::VoxelType from_c(sl_voxel_type type) { return static_cast<sl::VoxelType>(type); }

// Runs `call`, turning an exception into r->error; returns 0 on success.
template <class F>
int guarded(sl_renderer* r, F&& call) {
  if (r == nullptr) return 1;
  try {
    r->error.clear();
    call();
    return 0;
  } catch (const std::bad_alloc&) {
    r->error = "out of memory";
  } catch (const std::exception& e) {
    r->error = e.what();
  } catch (...) {
    r->error = "unknown failure while rendering";
  }
  return 1;
}

}  // namespace

extern "C" {

sl_renderer* sl_renderer_create(MPI_Comm comm, const sl_brick* brick, int width, int height, const char* transfer,
                                const char* method, int threads) {
  try {
    sl::BrickSource source;
    const sl_brick none{};
    const sl_brick& b = brick != nullptr ? *brick : none;
    source.voxels = b.voxels;
    source.type = from_c(b.type);
    bool unit_spacing = true;
    for (int a = 0; a < 3; ++a) {
      source.box.lo[static_cast<std::size_t>(a)] = b.lo[a];
      source.box.hi[static_cast<std::size_t>(a)] = b.hi[a];
      source.global_dims[static_cast<std::size_t>(a)] = b.global_dims[a];
      unit_spacing = unit_spacing && b.spacing[a] == 0;
    }
    for (int a = 0; a < 3; ++a) source.spacing[static_cast<std::size_t>(a)] = unit_spacing ? 1.0 : b.spacing[a];
    source.ghost = b.ghost;
    sl::RenderSettings settings;
    settings.width = width;
    settings.height = height;
    if (transfer != nullptr) settings.transfer = transfer;
    if (method != nullptr) settings.method = method;
    settings.threads = threads;
    if (brick == nullptr) {
      // A brick without voxels, which the Renderer refuses on every rank alike.
      source.box.hi = {1, 1, 1};
    }
    return new sl_renderer{sl::Renderer(comm, source, settings), {}};
  } catch (const std::exception& e) {
    std::fprintf(stderr, "sortlast: error: %s\n", e.what());
  } catch (...) {
    std::fprintf(stderr, "sortlast: error: unknown failure making a renderer\n");
  }
  return nullptr;
}

int sl_render(sl_renderer* r, double azimuth, double elevation, double zoom, int perspective, int root, float* out) {
  return guarded(r, [&] {
    const sl::RenderedFrame frame = r->renderer.render({azimuth, elevation, zoom, perspective != 0}, {root, false});
    if (!frame.pixels.empty()) {
      if (out == nullptr) throw sl::Error("the output of the root rank is a null pointer");
      std::memcpy(out, frame.pixels.data(), frame.pixels.size_bytes());
    }
  });
}

int sl_renderer_update(sl_renderer* r, const void* voxels) {
  return guarded(r, [&] { r->renderer.update(voxels); });
}

int sl_renderer_set_size(sl_renderer* r, int width, int height) {
  return guarded(r, [&] { r->renderer.set_size(width, height); });
}

int sl_renderer_set_method(sl_renderer* r, const char* method) {
  return guarded(r, [&] {
    if (method == nullptr) r->renderer.refuse_settings("sl_renderer_set_method was given a NULL method");
    r->renderer.set_method(method);
  });
}

int sl_renderer_set_options(sl_renderer* r, const sl_options* options) {
  return guarded(r, [&] {
    const sl_options defaults{};
    const sl_options& o = options != nullptr ? *options : defaults;
    if (!o.problem.empty()) r->renderer.refuse_settings(o.problem);
    r->renderer.set_options(o.options);
  });
}

int sl_renderer_set_threads(sl_renderer* r, int threads) {
  return guarded(r, [&] { r->renderer.set_threads(threads); });
}

int sl_renderer_set(sl_renderer* r, const char* name, const char* value) {
  return guarded(r, [&] {
    if (name == nullptr || value == nullptr) r->renderer.refuse_settings("sl_renderer_set was given a NULL string");
    r->renderer.set(name, value);
  });
}

int sl_renderer_get(sl_renderer* r, const char* name, char* out, size_t size) {
  int length = -1;
  const int failed = guarded(r, [&] {
    if (name == nullptr || out == nullptr) throw sl::Error("sl_renderer_get was given a NULL pointer");
    const std::string text = sl::setting_text(r->renderer.settings(), name);
    if (text.size() + 1 > size)
      throw sl::Error("sl_renderer_get: " + std::string(name) + " needs " + std::to_string(text.size() + 1) + " bytes");
    std::memcpy(out, text.c_str(), text.size() + 1);
    length = static_cast<int>(text.size());
  });
  return failed ? -1 : length;
}

int sl_renderer_set_transfer(sl_renderer* r, const char* transfer) {
  return guarded(r, [&] { r->renderer.set_transfer(transfer != nullptr ? transfer : "ct-skin"); });
}

int sl_renderer_get_size(const sl_renderer* r, int* width, int* height) {
  if (r == nullptr || width == nullptr || height == nullptr) return 1;
  *width = static_cast<int>(r->renderer.width());
  *height = static_cast<int>(r->renderer.height());
  return 0;
}

int sl_renderer_get_threads(const sl_renderer* r) { return r == nullptr ? 0 : r->renderer.threads(); }

int sl_renderer_write_png(sl_renderer* r, const char* path, const float* rgba) {
  return guarded(r, [&] {
    if (path == nullptr) throw sl::Error("sl_renderer_write_png: the path is NULL");
    if (rgba == nullptr) throw sl::Error("sl_renderer_write_png: the pixels are NULL");
    sl::write_png(path, rgba, r->renderer.width(), r->renderer.height());
  });
}

double sl_renderer_frame_seconds(const sl_renderer* r) { return r == nullptr ? 0.0 : r->renderer.stats().t_frame; }

const char* sl_renderer_error(const sl_renderer* r) {
  return r == nullptr ? "no renderer (it is NULL)" : r->error.c_str();
}

void sl_renderer_destroy(sl_renderer* r) { delete r; }

}  // extern "C"
