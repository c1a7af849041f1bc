// IceT images: what an IceTImage handle points at. An image is width x height pixels with an
// optional colour buffer (RGBA ubyte, RGBA float or RGB float, interleaved) and an optional depth
// buffer (float), rows from the bottom as OpenGL reads them. Its buffers are either its own or
// borrowed (the compositor's result, a client's pre-rendered pixels), valid until the next frame.
#pragma once

#include <IceT.h>

#include <cstddef>
#include <cstdint>
#include <memory>

namespace sortlast::icet {

// Bytes of one pixel's colour (0 for ICET_IMAGE_COLOR_NONE) and depth (0 for _NONE).
std::size_t color_bytes(IceTEnum color_format);
std::size_t depth_bytes(IceTEnum depth_format);

class Image {
 public:
  static constexpr std::uint32_t kMagic = 0x1CE7113Au;

  // Makes this image width x height of the formats with buffers of its own (kept and reused when
  // they are large enough; their contents are then undefined).
  void resize(IceTSizeType width, IceTSizeType height, IceTEnum color_format, IceTEnum depth_format);
  // Makes this image width x height of the formats over buffers it does not own.
  void borrow(IceTSizeType width, IceTSizeType height, IceTEnum color_format, void* color, IceTEnum depth_format,
              float* depth);

  IceTImage handle() { return IceTImage{this}; }
  // The image behind a handle, or null for a null or foreign handle (which `function` reports).
  static Image* of(IceTImage image, const char* function);

  IceTSizeType width() const { return width_; }
  IceTSizeType height() const { return height_; }
  std::int64_t pixels() const { return static_cast<std::int64_t>(width_) * height_; }
  IceTEnum color_format() const { return color_format_; }
  IceTEnum depth_format() const { return depth_format_; }
  void* color() const { return color_; }
  float* depth() const { return depth_; }

 private:
  std::uint32_t magic_ = kMagic;
  IceTSizeType width_ = 0, height_ = 0;
  IceTEnum color_format_ = ICET_IMAGE_COLOR_NONE, depth_format_ = ICET_IMAGE_DEPTH_NONE;
  void* color_ = nullptr;
  float* depth_ = nullptr;
  std::unique_ptr<std::byte[]> color_storage_, depth_storage_;
  std::size_t color_capacity_ = 0, depth_capacity_ = 0;
};

}  // namespace sortlast::icet
