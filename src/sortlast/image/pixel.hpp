// Pixel formats and the "over" operator.
//
// Every pixel is premultiplied: colour channels already carry the opacity. The last channel is
// the opacity (alpha). A pixel is blank when every channel is exactly zero; compositing a blank
// pixel over anything, or anything over a blank pixel, leaves the other pixel unchanged, which is
// what lets the sparse encodings skip blank pixels without changing the result.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace sortlast {

// A pixel of N channels of type T; channel N-1 is the opacity.
template <class T, int N>
struct Pixel {
  using channel_type = T;
  static constexpr int channels = N;
  T c[N];

  T alpha() const { return c[N - 1]; }
  friend bool operator==(const Pixel&, const Pixel&) = default;
};

using GA64 = Pixel<double, 2>;    // intensity + opacity as float64: the paper's 16-byte pixel
using RGBA32 = Pixel<float, 4>;   // premultiplied colour + opacity as float32 (16 bytes)
using GA32 = Pixel<float, 2>;     // intensity + opacity as float32 (8 bytes)
using RGBA8 = Pixel<std::uint8_t, 4>;  // premultiplied colour + opacity as 8-bit (4 bytes)

static_assert(sizeof(GA64) == 16 && sizeof(RGBA32) == 16 && sizeof(GA32) == 8 && sizeof(RGBA8) == 4);

enum class PixelFormat { ga64, rgba32, ga32, rgba8 };

// The user-facing name of a format ("ga64", ...), and the reverse; parse throws on an unknown name.
std::string_view format_name(PixelFormat format);
PixelFormat parse_format(std::string_view name);
std::size_t format_bytes(PixelFormat format);
int format_channels(PixelFormat format);

template <class P> struct FormatOf;
template <> struct FormatOf<GA64> { static constexpr PixelFormat value = PixelFormat::ga64; };
template <> struct FormatOf<RGBA32> { static constexpr PixelFormat value = PixelFormat::rgba32; };
template <> struct FormatOf<GA32> { static constexpr PixelFormat value = PixelFormat::ga32; };
template <> struct FormatOf<RGBA8> { static constexpr PixelFormat value = PixelFormat::rgba8; };

// Calls f(P{}) with the pixel type of `format`, so that templated code can be reached from a
// run-time format choice.
template <class F>
decltype(auto) visit_format(PixelFormat format, F&& f) {
  switch (format) {
    case PixelFormat::ga64: return f(GA64{});
    case PixelFormat::rgba32: return f(RGBA32{});
    case PixelFormat::ga32: return f(GA32{});
    case PixelFormat::rgba8: return f(RGBA8{});
  }
  return f(GA64{});
}

// True when every channel is exactly zero.
template <class T, int N>
inline bool is_blank(const Pixel<T, N>& p) {
  bool blank = true;
  for (int i = 0; i < N; ++i) blank &= (p.c[i] == T(0));
  return blank;
}

// front over back = front + (1 - front.alpha) * back, channel by channel.
template <class T, int N>
inline Pixel<T, N> over(const Pixel<T, N>& front, const Pixel<T, N>& back) {
  Pixel<T, N> out;
  const T transmit = T(1) - front.c[N - 1];
  for (int i = 0; i < N; ++i) out.c[i] = front.c[i] + transmit * back.c[i];
  return out;
}

// 8-bit channels: front + round((255 - front.alpha) * back / 255), which saturates at 255 only if
// the inputs were not premultiplied.
template <>
inline RGBA8 over(const RGBA8& front, const RGBA8& back) {
  // 16-bit arithmetic throughout (255 * 255 + 128 + 254 < 65536), which vectorises well.
  RGBA8 out;
  const std::uint16_t transmit = static_cast<std::uint16_t>(255u - front.c[3]);
  for (int i = 0; i < 4; ++i) {
    const auto scaled = static_cast<std::uint16_t>(transmit * back.c[i] + 128u);
    const auto v = static_cast<std::uint16_t>(front.c[i] + ((scaled + (scaled >> 8)) >> 8));
    out.c[i] = static_cast<std::uint8_t>(v > 255u ? 255u : v);
  }
  return out;
}

}  // namespace sortlast
