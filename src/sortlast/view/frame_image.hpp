// A composited frame as the image file the page draws: JPEG for previews, PNG for full frames.
#pragma once

#include <cstdint>
#include <vector>

#include "sortlast/view/messages.hpp"

namespace sortlast::view {

// 8-bit pixels, rows top first, no padding: `channels` 3 (RGB) or 4 (RGBA, non-premultiplied;
// JPEG drops the alpha).
struct PixelView {
  const std::uint8_t* pixels = nullptr;
  std::int64_t width = 0, height = 0;
  int channels = 3;
};

// The JPEG file (libjpeg-turbo, 4:2:0, `jpeg_quality` 1..100) of `image`. Throws
// std::invalid_argument for a malformed view, std::runtime_error with libjpeg-turbo's message.
std::vector<std::uint8_t> encode_jpeg(const PixelView& image, int jpeg_quality = 85);

// The PNG file of `image` (lossless). Throws as encode_jpeg does.
std::vector<std::uint8_t> encode_png(const PixelView& image);

// The file a frame of `quality` travels as, and its format's name ("jpeg", "png").
std::vector<std::uint8_t> encode_frame(const PixelView& image, Quality quality);
const char* frame_format(Quality quality);

}  // namespace sortlast::view
