// Conversions between .npy arrays and images, and from images to 8-bit display colour.
//
// An image array has shape (height, width, channels), row 0 first, with channels equal to the
// pixel's channel count (2 for intensity + opacity, 4 for RGBA, 5 for RGBA + depth), premultiplied.
// In depth arrays (rgbaz32) a blank pixel is one of opacity 0 or depth +inf; it is written as
// (0, 0, 0, 0, +inf).
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "sortlast/image/image.hpp"
#include "sortlast/image/pixel.hpp"
#include "sortlast/io/npy.hpp"

namespace sortlast {

// The image in `array`, converted to pixel type P (P is GA64, RGBA32, GA32, RGBA8 or RGBAZ32).
// Accepts float32, float64 and uint8 (read as v / 255) data; into RGBA8 a value v becomes
// round(clamp(v, 0, 1) * 255). Throws std::runtime_error starting with `name` when the shape is
// not (H, W, P::channels), the data length disagrees with it, or a value is NaN or infinite (but
// for a depth of +inf). Blank depth pixels come out all zero (clear_blank_pixels).
template <class P>
Image<P> image_from_npy(const NpyArray& array, const std::string& name);

// Checks the values of an image array of shape (H, W, C) before it is composited: every value
// must be finite and not negative, and the opacity (channel C-1) at most 1. With 5 channels
// (RGBA + depth) the opacity is channel 3 and the depth, channel 4, may be any number or +inf but
// not NaN or -inf. With `clamp` false, throws std::runtime_error naming `name`, the pixel, the
// channel and the value of the first bad one. With `clamp` true, sets NaN and negative values to 0
// and +inf or an opacity above 1 to 1 (a NaN depth to +inf, -inf to the lowest float), leaves
// every other value alone, and returns how many values it changed. uint8 arrays always pass.
std::int64_t check_pixel_values(NpyArray& array, const std::string& name, bool clamp);

// `image` as an array of shape (height, width, P::channels) of `type`: float32 or float64, or
// uint8 for RGBA8 images only (RGBA8 channels become v / 255 as floats). Throws
// std::invalid_argument for uint8 with another pixel type.
template <class P>
NpyArray npy_from_image(const Image<P>& image, NpyType type);

// The pixel format a compositing run would use for `array`: float64 with 2 channels is ga64,
// float32 with 2 is ga32, float32 or float64 with 4 is rgba32, uint8 with 4 is rgba8, float32 or
// float64 with 5 is rgbaz32. Throws
// std::runtime_error starting with `name` when the array is not such an image.
PixelFormat default_format_for(const NpyArray& array, const std::string& name);

// A display colour with components in [0, 1].
struct DisplayColor {
  double r = 0, g = 0, b = 0;
};

// `image` as 8-bit RGB, 3 bytes per pixel, row 0 first, composited over `background`: channels are
// clamped to [0, 1], intensity images become gray, and each colour is c + (1 - alpha) * bg.
template <class P>
std::vector<std::uint8_t> display_rgb(const Image<P>& image, DisplayColor background = {});

// The same for `pixels`, an image's pixels row-major (a compositor's final image, for example).
template <class P>
std::vector<std::uint8_t> display_rgb(std::span<const P> pixels, DisplayColor background = {});

// The same bytes written to `rgb`, which must hold 3 bytes a pixel of `pixels` (a row of a
// frame, for example). Throws std::invalid_argument for an `rgb` of another size.
template <class P>
void display_rgb_into(std::span<const P> pixels, std::span<std::uint8_t> rgb, DisplayColor background = {});

}  // namespace sortlast
