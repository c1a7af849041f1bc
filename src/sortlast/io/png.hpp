// 8-bit PNG files through libpng: writing images for people to look at, reading them back in tests.
#pragma once

#include <cstdint>
#include <filesystem>
#include <vector>

#include "sortlast/image/image.hpp"
#include "sortlast/io/image_io.hpp"

namespace sortlast {

// How write_png and encode_png compress (lossless either way): zlib's level, and the one PNG
// row filter of every row ("up": each byte less the byte above it).
inline constexpr int kPngZlibLevel = 1;
inline constexpr const char* kPngRowFilter = "up";

// Writes a width x height 8-bit PNG of `channels` per pixel (1 gray, 2 gray + alpha, 3 RGB,
// 4 RGBA) from `pixels`, row-major with the top row first and no row padding. Written atomically;
// throws std::runtime_error naming `path` (with libpng's message) on failure, leaving no file.
void write_png(const std::filesystem::path& path, std::int64_t width, std::int64_t height, int channels,
               const std::uint8_t* pixels);

// The same PNG as write_png, as bytes in memory (for the viewer's socket), compressed for speed
// (kPngZlibLevel). Throws std::runtime_error naming the problem on bad arguments.
std::vector<std::uint8_t> encode_png(std::int64_t width, std::int64_t height, int channels, const std::uint8_t* pixels);

// Writes `image` as an RGB PNG, row 0 at the top, composited over `background` as display_rgb does.
template <class P>
void write_png(const std::filesystem::path& path, const Image<P>& image, DisplayColor background = {}) {
  const std::vector<std::uint8_t> rgb = display_rgb(image, background);
  write_png(path, image.width(), image.height(), 3, rgb.data());
}

// An 8-bit image as read from a PNG: `channels` bytes per pixel, rows top first, no padding.
struct PngImage {
  std::int64_t width = 0, height = 0;
  int channels = 0;  // 1 gray, 2 gray + alpha, 3 RGB, 4 RGBA
  std::vector<std::uint8_t> pixels;
};

// Reads the PNG at `path`, expanding palettes and low bit depths to 8-bit channels and stripping
// 16-bit samples to 8 bits. Throws std::runtime_error naming `path` and the problem.
PngImage read_png(const std::filesystem::path& path);

}  // namespace sortlast
