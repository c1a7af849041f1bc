#include "sortlast/image/pixel.hpp"

#include <stdexcept>

namespace sortlast {

std::string_view format_name(PixelFormat format) {
  switch (format) {
    case PixelFormat::ga64: return "ga64";
    case PixelFormat::rgba32: return "rgba32";
    case PixelFormat::ga32: return "ga32";
    case PixelFormat::rgba8: return "rgba8";
    case PixelFormat::rgbaz32: return "rgbaz32";
  }
  return "?";
}

PixelFormat parse_format(std::string_view name) {
  for (PixelFormat f : {PixelFormat::ga64, PixelFormat::rgba32, PixelFormat::ga32, PixelFormat::rgba8,
                        PixelFormat::rgbaz32})
    if (format_name(f) == name) return f;
  throw std::invalid_argument("unknown pixel format '" + std::string(name) +
                              "' (expected ga64, rgba32, ga32, rgba8 or rgbaz32)");
}

std::size_t format_bytes(PixelFormat format) {
  return visit_format(format, [](auto p) { return sizeof(p); });
}

int format_channels(PixelFormat format) {
  return visit_format(format, [](auto p) { return decltype(p)::channels; });
}

std::string_view operator_name(Operator op) {
  switch (op) {
    case Operator::over: return "over";
    case Operator::depth: return "depth";
  }
  return "?";
}

Operator parse_operator(std::string_view name) {
  for (Operator op : {Operator::over, Operator::depth})
    if (operator_name(op) == name) return op;
  throw std::invalid_argument("unknown operator '" + std::string(name) + "' (expected over or depth)");
}

Operator format_operator(PixelFormat format) {
  return visit_format(format, [](auto p) { return operator_of<decltype(p)>; });
}

void check_operator(Operator op, PixelFormat format) {
  if (op == format_operator(format)) return;
  if (op == Operator::depth)
    throw std::invalid_argument("operator 'depth' needs rgbaz32 pixels (RGBA + depth, 5 channels), not " +
                                std::string(format_name(format)) + " (" + std::to_string(format_channels(format)) +
                                " channels)");
  throw std::invalid_argument("operator '" + std::string(operator_name(op)) + "' does not composite " +
                              std::string(format_name(format)) + " pixels (RGBA + depth): they need operator 'depth'");
}

}  // namespace sortlast
