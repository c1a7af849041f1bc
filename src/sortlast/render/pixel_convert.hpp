// Conversion of the renderer's premultiplied RGBA32 subimages to the other pixel formats, so that
// compositing can run in any of them.
#pragma once

#include <algorithm>
#include <cmath>

#include "sortlast/image/image.hpp"

namespace sortlast {

// One pixel: GA formats take the luminance (0.299 r + 0.587 g + 0.114 b, still premultiplied)
// and the opacity; RGBA8 rounds each channel of [0, 1] to 0..255. Blank stays blank.
template <class P>
P convert_pixel(const RGBA32& p) {
  if constexpr (std::is_same_v<P, RGBA32>) {
    return p;
  } else if constexpr (std::is_base_of_v<RGBA8, P>) {
    P q;
    for (int i = 0; i < 4; ++i)
      q.c[i] = static_cast<std::uint8_t>(std::lround(std::clamp(p.c[i], 0.0f, 1.0f) * 255.0f));
    return q;
  } else {
    using T = typename P::channel_type;
    const float lum = 0.299f * p.c[0] + 0.587f * p.c[1] + 0.114f * p.c[2];
    return P{{static_cast<T>(lum), static_cast<T>(p.c[3])}};
  }
}

// The way back, for showing a pixel of any format: grey to r = g = b, 8 bits to 0..1.
template <class P>
RGBA32 rgba32_of(const P& p) {
  if constexpr (std::is_same_v<P, RGBA32>) {
    return p;
  } else if constexpr (std::is_base_of_v<RGBA8, P>) {
    RGBA32 q;
    for (int i = 0; i < 4; ++i) q.c[i] = static_cast<float>(p.c[i]) / 255.0f;
    return q;
  } else {
    const auto g = static_cast<float>(p.c[0]);
    return RGBA32{{g, g, g, static_cast<float>(p.c[1])}};
  }
}

// The whole image, pixel by pixel.
template <class P>
Image<P> convert_image(const Image<RGBA32>& image) {
  Image<P> out(image.width(), image.height());
  const RGBA32* in = image.data();
  P* o = out.data();
  for (std::int64_t i = 0; i < image.pixel_count(); ++i) o[i] = convert_pixel<P>(in[i]);
  return out;
}

}  // namespace sortlast
