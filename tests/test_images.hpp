// Deterministic test subimages shared by the unit and MPI tests.
#pragma once

#include <cstdint>
#include <random>

#include "sortlast/image/image.hpp"

namespace sortlast::testing {

// Turns a premultiplied float colour (channels in [0, 1]) into a pixel of type P.
template <class P>
P make_pixel(double value, double alpha) {
  P p{};
  using T = typename P::channel_type;
  for (int c = 0; c < P::channels - 1; ++c) {
    const double v = value * alpha * (0.5 + 0.5 * (c + 1) / P::channels);
    if constexpr (std::is_integral_v<T>) p.c[c] = static_cast<T>(v * 255 + 0.5);
    else p.c[c] = static_cast<T>(v);
  }
  if constexpr (std::is_integral_v<T>) p.c[P::channels - 1] = static_cast<T>(alpha * 255 + 0.5);
  else p.c[P::channels - 1] = static_cast<T>(alpha);
  return p;
}

// A sparse image: a random blob (a disc at a random place) of random premultiplied pixels with a
// sprinkling of blank pixels inside it, so that runs, rectangles and holes all occur.
template <class P>
Image<P> random_sparse_image(std::int64_t width, std::int64_t height, std::uint32_t seed, double hole_fraction = 0.2) {
  Image<P> image(width, height);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  // Centres in the middle half and radii of a quarter to a half of the shorter side, so that the
  // blobs of different ranks overlap and the compositing order matters.
  const double cx = (0.25 + 0.5 * unit(rng)) * static_cast<double>(width);
  const double cy = (0.25 + 0.5 * unit(rng)) * static_cast<double>(height);
  const double radius = (0.25 + 0.25 * unit(rng)) * static_cast<double>(std::min(width, height));
  for (std::int64_t y = 0; y < height; ++y)
    for (std::int64_t x = 0; x < width; ++x) {
      const double dx = static_cast<double>(x) - cx, dy = static_cast<double>(y) - cy;
      const double r1 = unit(rng), r2 = unit(rng), r3 = unit(rng);
      if (dx * dx + dy * dy > radius * radius || r1 < hole_fraction) continue;
      image.at(x, y) = make_pixel<P>(r2, 0.05 + 0.9 * r3);
    }
  return image;
}

// The largest absolute difference over all channels, as double.
template <class P>
double max_difference(const Image<P>& a, const Image<P>& b) {
  double worst = 0;
  for (std::size_t i = 0; i < a.pixels().size(); ++i)
    for (int c = 0; c < P::channels; ++c)
      worst = std::max(worst, std::abs(static_cast<double>(a.pixels()[i].c[c]) - static_cast<double>(b.pixels()[i].c[c])));
  return worst;
}

}  // namespace sortlast::testing
