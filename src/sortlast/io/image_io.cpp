#include "sortlast/io/image_io.hpp"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <type_traits>

namespace sortlast {

namespace {

[[noreturn]] void fail(const std::string& name, const std::string& problem) {
  throw std::runtime_error(name + ": " + problem);
}

// Clamps to [0, 1], sending NaN to 0.
double clamp01(double v) { return !(v > 0.0) ? 0.0 : (v > 1.0 ? 1.0 : v); }

std::uint8_t to_byte(double v) { return static_cast<std::uint8_t>(std::lround(clamp01(v) * 255.0)); }

// Element i of `array`, whose data the caller has checked holds at least i + 1 elements.
double element(const NpyArray& array, std::size_t i) {
  switch (array.type) {
    case NpyType::float32: {
      float v;
      std::memcpy(&v, array.data.data() + i * sizeof v, sizeof v);
      return v;
    }
    case NpyType::float64: {
      double v;
      std::memcpy(&v, array.data.data() + i * sizeof v, sizeof v);
      return v;
    }
    case NpyType::uint8: return std::to_integer<unsigned>(array.data[i]) / 255.0;
  }
  return 0.0;
}

template <class T>
void put(std::vector<std::byte>& data, std::size_t i, T v) {
  std::memcpy(data.data() + i * sizeof v, &v, sizeof v);
}

// The opacity channel of pixel type P: the last one, except in depth pixels (RGBA, then depth).
template <class P>
constexpr int alpha_channel() {
  return std::is_same_v<P, RGBAZ32> ? 3 : P::channels - 1;
}

// In an array of `channels` channels (5 is RGBA + depth), the opacity channel and the depth channel
// (-1 for none).
int alpha_channel_of(std::size_t channels) { return channels == 5 ? 3 : static_cast<int>(channels) - 1; }
int depth_channel_of(std::size_t channels) { return channels == 5 ? 4 : -1; }

// A channel of pixel type P as a double in the units of the float formats.
template <class P>
double channel_value(const P& p, int c) {
  if constexpr (std::is_same_v<typename P::channel_type, std::uint8_t>) return p.c[c] / 255.0;
  else return static_cast<double>(p.c[c]);
}

}  // namespace

template <class P>
Image<P> image_from_npy(const NpyArray& array, const std::string& name) {
  constexpr int channels = P::channels;
  const std::string format(format_name(FormatOf<P>::value));
  const std::string shape = npy_shape_string(array.shape);
  if (array.shape.size() != 3 || array.shape[2] != channels)
    fail(name, "shape " + shape + " is not an image of shape (height, width, " + std::to_string(channels) +
                   ") as format " + format + " needs");
  const std::int64_t count = npy_element_count(array.shape);
  const auto element_size = static_cast<std::int64_t>(npy_type_size(array.type));
  if (count < 0 || count > INT64_MAX / element_size ||
      static_cast<std::int64_t>(array.data.size()) != count * element_size)
    fail(name, "data holds " + std::to_string(array.data.size()) + " bytes, which does not match shape " +
                   shape + " of " + std::string(npy_type_name(array.type)));
  Image<P> image;
  try {
    image = Image<P>(array.shape[1], array.shape[0]);
  } catch (const std::exception& e) {
    fail(name, e.what());
  }
  P* out = image.data();
  const auto pixels = static_cast<std::size_t>(image.pixel_count());
  const auto where = [&](std::size_t i, int c) {
    const auto w = static_cast<std::size_t>(image.width());
    return "channel " + std::to_string(c) + " of pixel (x " + std::to_string(i % w) + ", y " +
           std::to_string(i / w) + ")";
  };
  for (std::size_t i = 0; i < pixels; ++i) {
    for (int c = 0; c < channels; ++c) {
      const double v = element(array, i * channels + static_cast<std::size_t>(c));
      const bool background_depth = std::is_same_v<P, RGBAZ32> && c == 4 && v == HUGE_VAL;  // +inf is allowed there
      if (!std::isfinite(v) && !background_depth)
        fail(name, where(i, c) + " is " + (std::isnan(v) ? "NaN" : "infinite"));
      using T = typename P::channel_type;
      if constexpr (std::is_same_v<T, std::uint8_t>) {
        out[i].c[c] = to_byte(v);
      } else {
        if (!background_depth && std::fabs(v) > static_cast<double>(std::numeric_limits<T>::max()))
          fail(name, where(i, c) + " is " + std::to_string(v) + ", outside the range of " + format);
        out[i].c[c] = static_cast<T>(v);
      }
    }
  }
  if constexpr (std::is_same_v<P, RGBAZ32>) clear_blank_pixels(image.data(), image.pixel_count());
  return image;
}

namespace {

// True when value `v` of a channel (`alpha` when it is the opacity) may be composited.
template <class T>
bool valid_value(T v, bool alpha) {
  return v >= T(0) && (alpha ? v <= T(1) : !std::isinf(v));  // NaN fails every comparison
}

// True when `v` may be a depth: any number or +inf (the background), not NaN or -inf.
template <class T>
bool valid_depth(T v) {
  return v > -std::numeric_limits<T>::infinity();
}

// What is wrong with an invalid value, for messages: "NaN", "-0.25, negative", ...
template <class T>
std::string value_problem(T v, bool depth = false) {
  if (std::isnan(v)) return "NaN";
  if (std::isinf(v)) return v > 0 ? "infinite" : "-infinite";
  char text[32];
  std::snprintf(text, sizeof text, "%.9g", static_cast<double>(v));
  return std::string(text) + (depth ? "" : v < T(0) ? ", negative" : ", above 1");
}

template <class T>
std::int64_t check_values_of(NpyArray& array, const std::string& name, bool clamp) {
  const auto channels = static_cast<std::size_t>(array.shape[2]);
  const auto width = static_cast<std::size_t>(array.shape[1]);
  const auto alpha = static_cast<std::size_t>(alpha_channel_of(channels));
  const int depth = depth_channel_of(channels);
  const std::size_t pixels = array.data.size() / sizeof(T) / channels;
  std::int64_t changed = 0;
  std::byte* at = array.data.data();
  for (std::size_t pixel = 0; pixel < pixels; ++pixel) {
    for (std::size_t c = 0; c < channels; ++c, at += sizeof(T)) {
      T v;
      std::memcpy(&v, at, sizeof v);
      const bool is_depth = static_cast<int>(c) == depth;
      if (is_depth ? valid_depth(v) : valid_value(v, c == alpha)) continue;
      if (!clamp)
        fail(name, "channel " + std::to_string(c) + (c == alpha ? " (opacity)" : is_depth ? " (depth)" : "") +
                       " of pixel (x " + std::to_string(pixel % width) + ", y " + std::to_string(pixel / width) +
                       ") is " + value_problem(v, is_depth) + " (--sanitize clamps such values)");
      // A NaN depth becomes the background, -inf the nearest finite depth.
      const T fixed = is_depth ? (std::isnan(v) ? std::numeric_limits<T>::infinity() : std::numeric_limits<T>::lowest())
                      : std::isnan(v) || v < T(0) ? T(0) : T(1);
      std::memcpy(at, &fixed, sizeof fixed);
      ++changed;
    }
  }
  return changed;
}

}  // namespace

std::int64_t check_pixel_values(NpyArray& array, const std::string& name, bool clamp) {
  const std::int64_t count = npy_element_count(array.shape);
  const auto element_size = static_cast<std::int64_t>(npy_type_size(array.type));
  if (array.shape.size() != 3 || array.shape[2] < 1 || count < 0 || count > INT64_MAX / element_size ||
      static_cast<std::uint64_t>(count * element_size) != array.data.size())
    fail(name, "shape " + npy_shape_string(array.shape) + " of " + std::to_string(array.data.size()) +
                   " bytes is not an image of shape (height, width, channels)");
  switch (array.type) {
    case NpyType::float32: return check_values_of<float>(array, name, clamp);
    case NpyType::float64: return check_values_of<double>(array, name, clamp);
    case NpyType::uint8: return 0;
  }
  return 0;
}

template <class P>
NpyArray npy_from_image(const Image<P>& image, NpyType type) {
  constexpr int channels = P::channels;
  constexpr bool byte_pixels = std::is_same_v<typename P::channel_type, std::uint8_t>;
  if (type == NpyType::uint8 && !byte_pixels)
    throw std::invalid_argument("uint8 arrays are written only from rgba8 images, not " +
                                std::string(format_name(FormatOf<P>::value)));
  NpyArray array;
  array.type = type;
  array.shape = {image.height(), image.width(), channels};
  const auto pixels = static_cast<std::size_t>(image.pixel_count());
  array.data.resize(pixels * channels * npy_type_size(type));
  const P* in = image.data();
  for (std::size_t i = 0; i < pixels; ++i) {
    P pixel = in[i];
    if constexpr (std::is_same_v<P, RGBAZ32>) mark_background(&pixel, 1);
    for (int c = 0; c < channels; ++c) {
      const std::size_t k = i * channels + static_cast<std::size_t>(c);
      switch (type) {
        case NpyType::float32: put(array.data, k, static_cast<float>(channel_value(pixel, c))); break;
        case NpyType::float64: put(array.data, k, channel_value(pixel, c)); break;
        case NpyType::uint8: array.data[k] = std::byte{static_cast<std::uint8_t>(pixel.c[c])}; break;
      }
    }
  }
  return array;
}

PixelFormat default_format_for(const NpyArray& array, const std::string& name) {
  const std::string shape = npy_shape_string(array.shape);
  if (array.shape.size() != 3 || (array.shape[2] != 2 && array.shape[2] != 4 && array.shape[2] != 5))
    fail(name, "shape " + shape + " is not an image of shape (height, width, 2), (height, width, 4) or (height, width, 5)");
  if (array.shape[2] == 5) {
    if (array.type == NpyType::uint8) fail(name, "uint8 image of shape " + shape + " is not supported (depth images are float)");
    return PixelFormat::rgbaz32;
  }
  const bool rgba = array.shape[2] == 4;
  switch (array.type) {
    case NpyType::float64: return rgba ? PixelFormat::rgba32 : PixelFormat::ga64;
    case NpyType::float32: return rgba ? PixelFormat::rgba32 : PixelFormat::ga32;
    case NpyType::uint8:
      if (rgba) return PixelFormat::rgba8;
      fail(name, "uint8 image of shape " + shape + " is not supported (uint8 images are RGBA)");
  }
  fail(name, "unsupported dtype");
}

template <class P>
std::vector<std::uint8_t> display_rgb(const Image<P>& image, DisplayColor background) {
  return display_rgb(std::span<const P>(image.data(), static_cast<std::size_t>(image.pixel_count())), background);
}

template <class P>
std::vector<std::uint8_t> display_rgb(std::span<const P> image, DisplayColor background) {
  std::vector<std::uint8_t> rgb(image.size() * 3);
  display_rgb_into(image, std::span(rgb), background);
  return rgb;
}

template <class P>
void display_rgb_into(std::span<const P> image, std::span<std::uint8_t> rgb, DisplayColor background) {
  if (rgb.size() != image.size() * 3)
    throw std::invalid_argument("display_rgb_into: " + std::to_string(rgb.size()) + " bytes for " +
                                std::to_string(image.size()) + " pixels (3 bytes a pixel)");
  const double bg[3] = {clamp01(background.r), clamp01(background.g), clamp01(background.b)};
  const std::size_t pixels = image.size();
  const P* in = image.data();
  std::uint8_t* out = rgb.data();
  using Channel = typename P::channel_type;
  if constexpr (std::is_same_v<Channel, float>) {
    if (bg[0] == 0 && bg[1] == 0 && bg[2] == 0) {
      // Over black each byte is round(clamp(channel) * 255), which for a float channel (at most
      // 24 significant bits, so v + 0.5 is exact in double) equals to_byte's lround: the same
      // bytes, in a loop the compiler vectorises (lround is a call per channel).
      for (std::size_t i = 0; i < pixels; ++i)
        for (int k = 0; k < 3; ++k) {
          const double v = clamp01(static_cast<double>(in[i].c[P::channels == 2 ? 0 : k])) * 255.0;
          out[i * 3 + static_cast<std::size_t>(k)] = static_cast<std::uint8_t>(static_cast<int>(v + 0.5));
        }
      return;
    }
  }
  for (std::size_t i = 0; i < pixels; ++i) {
    const double transmit = 1.0 - clamp01(channel_value(in[i], alpha_channel<P>()));
    for (int k = 0; k < 3; ++k) {
      const double colour = clamp01(channel_value(in[i], P::channels == 2 ? 0 : k));
      out[i * 3 + static_cast<std::size_t>(k)] = to_byte(colour + transmit * bg[k]);
    }
  }
}

template Image<GA64> image_from_npy<GA64>(const NpyArray&, const std::string&);
template Image<RGBA32> image_from_npy<RGBA32>(const NpyArray&, const std::string&);
template Image<GA32> image_from_npy<GA32>(const NpyArray&, const std::string&);
template Image<RGBA8> image_from_npy<RGBA8>(const NpyArray&, const std::string&);
template Image<RGBAZ32> image_from_npy<RGBAZ32>(const NpyArray&, const std::string&);

template NpyArray npy_from_image<GA64>(const Image<GA64>&, NpyType);
template NpyArray npy_from_image<RGBA32>(const Image<RGBA32>&, NpyType);
template NpyArray npy_from_image<GA32>(const Image<GA32>&, NpyType);
template NpyArray npy_from_image<RGBA8>(const Image<RGBA8>&, NpyType);
template NpyArray npy_from_image<RGBAZ32>(const Image<RGBAZ32>&, NpyType);

template std::vector<std::uint8_t> display_rgb<GA64>(const Image<GA64>&, DisplayColor);
template std::vector<std::uint8_t> display_rgb<RGBA32>(const Image<RGBA32>&, DisplayColor);
template std::vector<std::uint8_t> display_rgb<GA32>(const Image<GA32>&, DisplayColor);
template std::vector<std::uint8_t> display_rgb<RGBA8>(const Image<RGBA8>&, DisplayColor);
template std::vector<std::uint8_t> display_rgb<RGBAZ32>(const Image<RGBAZ32>&, DisplayColor);
template std::vector<std::uint8_t> display_rgb<GA64>(std::span<const GA64>, DisplayColor);
template std::vector<std::uint8_t> display_rgb<RGBA32>(std::span<const RGBA32>, DisplayColor);
template std::vector<std::uint8_t> display_rgb<GA32>(std::span<const GA32>, DisplayColor);
template std::vector<std::uint8_t> display_rgb<RGBA8>(std::span<const RGBA8>, DisplayColor);
template std::vector<std::uint8_t> display_rgb<RGBAZ32>(std::span<const RGBAZ32>, DisplayColor);
template void display_rgb_into<GA64>(std::span<const GA64>, std::span<std::uint8_t>, DisplayColor);
template void display_rgb_into<RGBA32>(std::span<const RGBA32>, std::span<std::uint8_t>, DisplayColor);
template void display_rgb_into<GA32>(std::span<const GA32>, std::span<std::uint8_t>, DisplayColor);
template void display_rgb_into<RGBA8>(std::span<const RGBA8>, std::span<std::uint8_t>, DisplayColor);
template void display_rgb_into<RGBAZ32>(std::span<const RGBAZ32>, std::span<std::uint8_t>, DisplayColor);

}  // namespace sortlast
