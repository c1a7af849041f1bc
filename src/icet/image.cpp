// IceT's image functions: icetImageNull, icetImageIsNull, the sizes and formats, the buffer
// pointers (icetImageGetColor*, icetImageGetDepth*) and the copies with their conversions
// (icetImageCopyColor*, icetImageCopyDepthf), as IceT's man pages define them. A request that does
// not fit the image (ubyte colour from a float image, a depth from an image without one) raises
// IceT's error and returns null or copies nothing.
#include "icet/image.hpp"

#include <cstring>

#include "icet/context.hpp"

namespace sortlast::icet {

std::size_t color_bytes(IceTEnum f) {
  switch (f) {
    case ICET_IMAGE_COLOR_RGBA_UBYTE: return 4;
    case ICET_IMAGE_COLOR_RGBA_FLOAT: return 16;
    case ICET_IMAGE_COLOR_RGB_FLOAT: return 12;
    default: return 0;
  }
}

std::size_t depth_bytes(IceTEnum f) { return f == ICET_IMAGE_DEPTH_FLOAT ? 4 : 0; }

namespace {

std::byte* reserve(std::unique_ptr<std::byte[]>& storage, std::size_t& capacity, std::size_t bytes) {
  if (bytes > capacity) {
    // Aligned for vector loads; new[] of std::byte gives the default new alignment (16).
    storage = std::make_unique<std::byte[]>(bytes);
    capacity = bytes;
  }
  return bytes > 0 ? storage.get() : nullptr;
}

}  // namespace

void Image::resize(IceTSizeType width, IceTSizeType height, IceTEnum color_format, IceTEnum depth_format) {
  width_ = width;
  height_ = height;
  color_format_ = color_format;
  depth_format_ = depth_format;
  const auto n = static_cast<std::size_t>(pixels());
  color_ = reserve(color_storage_, color_capacity_, n * color_bytes(color_format));
  depth_ = reinterpret_cast<float*>(reserve(depth_storage_, depth_capacity_, n * depth_bytes(depth_format)));
}

void Image::borrow(IceTSizeType width, IceTSizeType height, IceTEnum color_format, void* color, IceTEnum depth_format,
                   float* depth) {
  width_ = width;
  height_ = height;
  color_format_ = color_format;
  depth_format_ = depth_format;
  color_ = color;
  depth_ = depth;
}

Image* Image::of(IceTImage image, const char* function) {
  auto* i = static_cast<Image*>(image.opaque_internals);
  if (i == nullptr) return nullptr;
  if (i->magic_ != kMagic) {
    error(ICET_INVALID_VALUE, function, "not an image of this library");
    return nullptr;
  }
  return i;
}

}  // namespace sortlast::icet

using namespace sortlast::icet;

namespace {

Image* color_of(IceTImage image, const char* function, bool want_float) {
  Image* i = Image::of(image, function);
  if (i == nullptr) return nullptr;
  const IceTEnum f = i->color_format();
  const bool ok = want_float ? (f == ICET_IMAGE_COLOR_RGBA_FLOAT || f == ICET_IMAGE_COLOR_RGB_FLOAT)
                             : f == ICET_IMAGE_COLOR_RGBA_UBYTE;
  if (!ok) {
    error(ICET_INVALID_OPERATION, function,
          "the image's colour format " + hex(f) + (want_float ? " is not of type float" : " is not of type ubyte"));
    return nullptr;
  }
  return i;
}

// The image a copy reads, after the checks IceT makes: `format_ok` (the format to copy into is of
// the right type, else `format_problem`), an image with the data, a buffer to copy into.
const Image* copy_source(IceTImage image, const void* out, bool format_ok, const std::string& format_problem,
                         bool depth, const char* function) {
  if (!format_ok) {
    error(ICET_INVALID_ENUM, function, format_problem);
    return nullptr;
  }
  const Image* i = Image::of(image, function);
  if (i == nullptr ||
      (depth ? i->depth_format() == ICET_IMAGE_DEPTH_NONE : i->color_format() == ICET_IMAGE_COLOR_NONE)) {
    error(ICET_INVALID_OPERATION, function, depth ? "the image has no depth data" : "the image has no colour data");
    return nullptr;
  }
  if (out == nullptr) {
    error(ICET_INVALID_VALUE, function, "the buffer to copy into is null");
    return nullptr;
  }
  return i;
}

Image* depth_of(IceTImage image, const char* function) {
  Image* i = Image::of(image, function);
  if (i == nullptr) return nullptr;
  if (i->depth_format() != ICET_IMAGE_DEPTH_FLOAT) {
    error(ICET_INVALID_OPERATION, function, "the image has no float depth");
    return nullptr;
  }
  return i;
}

}  // namespace

extern "C" {

IceTImage icetImageNull(void) { return IceTImage{nullptr}; }
IceTBoolean icetImageIsNull(const IceTImage image) { return image.opaque_internals == nullptr ? ICET_TRUE : ICET_FALSE; }

IceTEnum icetImageGetColorFormat(const IceTImage image) {
  const Image* i = Image::of(image, "icetImageGetColorFormat");
  return i ? i->color_format() : ICET_IMAGE_COLOR_NONE;
}
IceTEnum icetImageGetDepthFormat(const IceTImage image) {
  const Image* i = Image::of(image, "icetImageGetDepthFormat");
  return i ? i->depth_format() : ICET_IMAGE_DEPTH_NONE;
}
IceTSizeType icetImageGetWidth(const IceTImage image) {
  const Image* i = Image::of(image, "icetImageGetWidth");
  return i ? i->width() : 0;
}
IceTSizeType icetImageGetHeight(const IceTImage image) {
  const Image* i = Image::of(image, "icetImageGetHeight");
  return i ? i->height() : 0;
}
IceTSizeType icetImageGetNumPixels(const IceTImage image) {
  const Image* i = Image::of(image, "icetImageGetNumPixels");
  return i ? static_cast<IceTSizeType>(i->pixels()) : 0;
}

IceTUByte* icetImageGetColorub(IceTImage image) {
  Image* i = color_of(image, "icetImageGetColorub", false);
  return i ? static_cast<IceTUByte*>(i->color()) : nullptr;
}
IceTUInt* icetImageGetColorui(IceTImage image) {
  Image* i = color_of(image, "icetImageGetColorui", false);
  return i ? static_cast<IceTUInt*>(i->color()) : nullptr;
}
IceTFloat* icetImageGetColorf(IceTImage image) {
  Image* i = color_of(image, "icetImageGetColorf", true);
  return i ? static_cast<IceTFloat*>(i->color()) : nullptr;
}
IceTFloat* icetImageGetDepthf(IceTImage image) {
  Image* i = depth_of(image, "icetImageGetDepthf");
  return i ? i->depth() : nullptr;
}
const IceTUByte* icetImageGetColorcub(const IceTImage image) {
  Image* i = color_of(image, "icetImageGetColorcub", false);
  return i ? static_cast<const IceTUByte*>(i->color()) : nullptr;
}
const IceTUInt* icetImageGetColorcui(const IceTImage image) {
  Image* i = color_of(image, "icetImageGetColorcui", false);
  return i ? static_cast<const IceTUInt*>(i->color()) : nullptr;
}
const IceTFloat* icetImageGetColorcf(const IceTImage image) {
  Image* i = color_of(image, "icetImageGetColorcf", true);
  return i ? static_cast<const IceTFloat*>(i->color()) : nullptr;
}
const IceTFloat* icetImageGetDepthcf(const IceTImage image) {
  Image* i = depth_of(image, "icetImageGetDepthcf");
  return i ? i->depth() : nullptr;
}

void icetImageCopyColorub(const IceTImage image, IceTUByte* out, IceTEnum out_format) {
  const Image* i = copy_source(image, out, out_format == ICET_IMAGE_COLOR_RGBA_UBYTE,
                               "colour format " + hex(out_format) + " is not of type ubyte", false,
                               "icetImageCopyColorub");
  if (i == nullptr) return;
  const auto n = static_cast<std::size_t>(i->pixels());
  switch (i->color_format()) {
    case ICET_IMAGE_COLOR_RGBA_UBYTE: std::memcpy(out, i->color(), n * 4); break;
    case ICET_IMAGE_COLOR_RGBA_FLOAT: {
      const auto* in = static_cast<const IceTFloat*>(i->color());
      for (std::size_t k = 0; k < 4 * n; ++k) out[k] = static_cast<IceTUByte>(255 * in[k]);
      break;
    }
    default: {  // RGB float: opaque
      const auto* in = static_cast<const IceTFloat*>(i->color());
      for (std::size_t p = 0; p < n; ++p) {
        for (std::size_t c = 0; c < 3; ++c) out[4 * p + c] = static_cast<IceTUByte>(255 * in[3 * p + c]);
        out[4 * p + 3] = 255;
      }
    }
  }
}

void icetImageCopyColorf(const IceTImage image, IceTFloat* out, IceTEnum out_format) {
  const Image* i = copy_source(image, out,
                               out_format == ICET_IMAGE_COLOR_RGBA_FLOAT || out_format == ICET_IMAGE_COLOR_RGB_FLOAT,
                               "colour format " + hex(out_format) + " is not of type float", false,
                               "icetImageCopyColorf");
  if (i == nullptr) return;
  const auto n = static_cast<std::size_t>(i->pixels());
  const IceTEnum in_format = i->color_format();
  const std::size_t out_channels = out_format == ICET_IMAGE_COLOR_RGBA_FLOAT ? 4 : 3;
  if (in_format == out_format) {
    std::memcpy(out, i->color(), n * out_channels * sizeof(IceTFloat));
  } else if (in_format == ICET_IMAGE_COLOR_RGBA_UBYTE) {
    const auto* in = static_cast<const IceTUByte*>(i->color());
    for (std::size_t p = 0; p < n; ++p)
      for (std::size_t c = 0; c < out_channels; ++c) out[out_channels * p + c] = static_cast<IceTFloat>(in[4 * p + c]) / 255.0f;
  } else if (in_format == ICET_IMAGE_COLOR_RGBA_FLOAT) {  // to RGB
    const auto* in = static_cast<const IceTFloat*>(i->color());
    for (std::size_t p = 0; p < n; ++p)
      for (std::size_t c = 0; c < 3; ++c) out[3 * p + c] = in[4 * p + c];
  } else {  // RGB to RGBA: opaque
    const auto* in = static_cast<const IceTFloat*>(i->color());
    for (std::size_t p = 0; p < n; ++p) {
      for (std::size_t c = 0; c < 3; ++c) out[4 * p + c] = in[3 * p + c];
      out[4 * p + 3] = 1.0f;
    }
  }
}

void icetImageCopyDepthf(const IceTImage image, IceTFloat* out, IceTEnum out_format) {
  const Image* i = copy_source(image, out, out_format == ICET_IMAGE_DEPTH_FLOAT,
                               "depth format " + hex(out_format) + " is not of type float", true,
                               "icetImageCopyDepthf");
  if (i == nullptr) return;
  std::memcpy(out, i->depth(), static_cast<std::size_t>(i->pixels()) * sizeof(IceTFloat));
}

}  // extern "C"
