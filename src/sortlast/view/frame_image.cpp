#include "sortlast/view/frame_image.hpp"

#include <turbojpeg.h>

#include <memory>
#include <stdexcept>
#include <string>

#include "sortlast/io/png.hpp"

namespace sortlast::view {

namespace {

void check(const PixelView& image) {
  if (image.pixels == nullptr || image.width < 1 || image.height < 1 || image.width > kMaxImageSide * 2 ||
      image.height > kMaxImageSide * 2 || (image.channels != 3 && image.channels != 4))
    throw std::invalid_argument("frame image: " + std::to_string(image.width) + "x" + std::to_string(image.height) +
                                " pixels of " + std::to_string(image.channels) +
                                " channels is not an RGB or RGBA image of 1 to 8192 pixels a side");
}

struct CompressorCloser {
  void operator()(void* handle) const { tjDestroy(handle); }
};
struct JpegBufferFree {
  void operator()(unsigned char* buffer) const { tjFree(buffer); }
};

}  // namespace

std::vector<std::uint8_t> encode_jpeg(const PixelView& image, int jpeg_quality) {
  check(image);
  if (jpeg_quality < 1 || jpeg_quality > 100)
    throw std::invalid_argument("JPEG quality must be in 1..100, not " + std::to_string(jpeg_quality));
  std::unique_ptr<void, CompressorCloser> compressor(tjInitCompress());
  if (!compressor) throw std::runtime_error(std::string("JPEG: ") + tjGetErrorStr2(nullptr));
  unsigned char* out = nullptr;
  unsigned long size = 0;
  const int width = static_cast<int>(image.width), height = static_cast<int>(image.height);
  const int status = tjCompress2(compressor.get(), image.pixels, width, width * image.channels, height,
                                 image.channels == 3 ? TJPF_RGB : TJPF_RGBX, &out, &size, TJSAMP_420, jpeg_quality,
                                 TJFLAG_FASTDCT);
  std::unique_ptr<unsigned char, JpegBufferFree> owned(out);
  if (status != 0) throw std::runtime_error(std::string("JPEG: ") + tjGetErrorStr2(compressor.get()));
  return std::vector<std::uint8_t>(out, out + size);
}

std::vector<std::uint8_t> encode_png(const PixelView& image) {
  check(image);
  return sortlast::encode_png(image.width, image.height, image.channels, image.pixels);
}

std::vector<std::uint8_t> encode_frame(const PixelView& image, Quality quality) {
  return quality == Quality::preview ? encode_jpeg(image) : encode_png(image);
}

const char* frame_format(Quality quality) { return quality == Quality::preview ? "jpeg" : "png"; }

}  // namespace sortlast::view
