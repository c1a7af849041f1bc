#include "sortlast/image/pixel.hpp"

#include <stdexcept>

namespace sortlast {

std::string_view format_name(PixelFormat format) {
#define SORTLAST_FORMAT_NAME(name, Type) \
  case PixelFormat::name: return #name;
  switch (format) { SORTLAST_PIXEL_FORMATS(SORTLAST_FORMAT_NAME) }
#undef SORTLAST_FORMAT_NAME
  return "?";
}

std::string format_names() {
  std::string names;
  for (int i = 0; i < kPixelFormatCount; ++i) {
    if (i > 0) names += i + 1 == kPixelFormatCount ? " or " : ", ";
    names += format_name(kPixelFormats[i]);
  }
  return names;
}

PixelFormat parse_format(std::string_view name) {
  for (PixelFormat f : kPixelFormats)
    if (format_name(f) == name) return f;
  throw std::invalid_argument("unknown pixel format '" + std::string(name) + "' (expected " + format_names() + ")");
}

std::size_t format_bytes(PixelFormat format) {
  return visit_format(format, [](auto p) { return sizeof(p); });
}

int format_channels(PixelFormat format) {
  return visit_format(format, [](auto p) { return decltype(p)::channels; });
}

std::string_view channel_type_name(PixelFormat format) {
  return visit_format(format, [](auto p) -> std::string_view {
    using T = typename decltype(p)::channel_type;
    if constexpr (std::is_same_v<T, double>) return "float64";
    else if constexpr (std::is_same_v<T, float>) return "float32";
    else return "uint8";
  });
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
