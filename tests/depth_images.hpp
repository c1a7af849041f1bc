// Deterministic depth subimages (rgbaz32) for the depth-compositing tests, and the reference
// result computed directly: per pixel the nearest non-blank fragment, ties to the rank earlier
// in the order.
#pragma once

#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include "sortlast/image/image.hpp"

namespace sortlast::testing {

// Rank `rank`'s depth subimage: a random disc of fragments at few distinct depths (so that ranks
// tie), holes of every blank kind inside it (all zero, opacity 0 with colour and depth, depth
// +inf with colour), negative and zero depths, and nothing outside the disc.
inline Image<RGBAZ32> random_depth_image(std::int64_t width, std::int64_t height, std::uint32_t seed) {
  Image<RGBAZ32> image(width, height);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  const float inf = std::numeric_limits<float>::infinity();
  const double cx = (0.25 + 0.5 * unit(rng)) * static_cast<double>(width);
  const double cy = (0.25 + 0.5 * unit(rng)) * static_cast<double>(height);
  const double radius = (0.3 + 0.3 * unit(rng)) * static_cast<double>(std::min(width, height));
  for (std::int64_t y = 0; y < height; ++y)
    for (std::int64_t x = 0; x < width; ++x) {
      const double dx = static_cast<double>(x) - cx, dy = static_cast<double>(y) - cy;
      const float kind = unit(rng), a = 0.05f + 0.95f * unit(rng), v = unit(rng);
      const float depth = static_cast<float>(static_cast<int>(unit(rng) * 5.0f)) * 0.5f - 0.5f;  // -0.5 .. 1.5
      if (dx * dx + dy * dy > radius * radius) continue;
      RGBAZ32& p = image.at(x, y);
      if (kind < 0.08f) p = {{v, v, v, 0.0f, depth}};        // blank: opacity 0
      else if (kind < 0.16f) p = {{v * a, v, 0.5f, a, inf}};  // blank: background depth
      else if (kind < 0.22f) p = {};                          // blank: all zero
      else p = {{v * a, (1 - v) * a, 0.5f * a, a, depth}};
    }
  return image;
}

// The depth composite of `images` in `order` (front first): per pixel the nearest non-blank
// fragment, the one earliest in `order` among equal depths, or all zero where every image is blank.
inline Image<RGBAZ32> depth_reference(const std::vector<Image<RGBAZ32>>& images, const std::vector<int>& order) {
  Image<RGBAZ32> out(images[0].width(), images[0].height());
  for (std::int64_t i = 0; i < out.pixel_count(); ++i) {
    const RGBAZ32* best = nullptr;
    for (int r : order) {
      const RGBAZ32& p = images[static_cast<std::size_t>(r)].data()[i];
      const bool blank = p.c[3] == 0.0f || p.c[4] == std::numeric_limits<float>::infinity();
      if (!blank && (!best || p.c[4] < best->c[4])) best = &p;
    }
    if (best) out.data()[i] = *best;
  }
  return out;
}

}  // namespace sortlast::testing
