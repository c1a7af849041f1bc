#include "sortlast/image/pixel.hpp"

#include <stdexcept>

namespace sortlast {

std::string_view format_name(PixelFormat format) {
  switch (format) {
    case PixelFormat::ga64: return "ga64";
    case PixelFormat::rgba32: return "rgba32";
    case PixelFormat::ga32: return "ga32";
    case PixelFormat::rgba8: return "rgba8";
  }
  return "?";
}

PixelFormat parse_format(std::string_view name) {
  for (PixelFormat f : {PixelFormat::ga64, PixelFormat::rgba32, PixelFormat::ga32, PixelFormat::rgba8})
    if (format_name(f) == name) return f;
  throw std::invalid_argument("unknown pixel format '" + std::string(name) +
                              "' (expected ga64, rgba32, ga32 or rgba8)");
}

std::size_t format_bytes(PixelFormat format) {
  return visit_format(format, [](auto p) { return sizeof(p); });
}

int format_channels(PixelFormat format) {
  return visit_format(format, [](auto p) { return decltype(p)::channels; });
}

}  // namespace sortlast
