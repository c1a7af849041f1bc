// Pixel formats and the two compositing operators, "over" and "depth".
//
// Every pixel is premultiplied: colour channels already carry the opacity. In the colour formats
// the last channel is the opacity (alpha), and a pixel is blank when every channel is exactly zero;
// compositing a blank pixel over anything, or anything over a blank pixel, leaves the other pixel
// unchanged, which is what lets the sparse encodings skip blank pixels without changing the
// result. The depth format RGBAZ32 (below) has its own blank test with the same property under
// its own operator.
#pragma once

#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <string_view>
#include <type_traits>

#include "sortlast/image/pixel_format_table.hpp"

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

// RGBA8 whose "over" rounds each product down instead of to nearest (see over below): the same
// bytes, for callers that must match compositors with that arithmetic. Not a format of its own:
// the rgba8 format composited with the public Options' rounding "down" (api/compositor_api.cpp).
struct RGBA8Floor : RGBA8 {};
static_assert(sizeof(RGBA8Floor) == 4);

// A fragment of opaque geometry for depth compositing: premultiplied colour and opacity as
// float32 (c[0..3]), then its depth (c[4]; smaller is nearer, +inf is the background). Blank when
// the opacity is 0 or the depth is +inf. All-zero bytes are therefore blank, and all-zero is the
// one form blank pixels take inside the compositor (clear_blank_pixels), so fresh zeroed images
// are blank here as in the colour formats; callers see blank pixels as (0, 0, 0, 0, +inf)
// (mark_background). 20 bytes.
struct RGBAZ32 {
  using channel_type = float;
  static constexpr int channels = 5;
  float c[5];

  float alpha() const { return c[3]; }
  float depth() const { return c[4]; }
  friend bool operator==(const RGBAZ32&, const RGBAZ32&) = default;
};
static_assert(sizeof(RGBAZ32) == 20);

#define SORTLAST_FORMAT_ENUMERATOR(name, Type) name,
enum class PixelFormat { SORTLAST_PIXEL_FORMATS(SORTLAST_FORMAT_ENUMERATOR) };
#undef SORTLAST_FORMAT_ENUMERATOR

#define SORTLAST_FORMAT_ONE(name, Type) +1
inline constexpr int kPixelFormatCount = 0 SORTLAST_PIXEL_FORMATS(SORTLAST_FORMAT_ONE);
#undef SORTLAST_FORMAT_ONE

// Every format, in enumerator order.
#define SORTLAST_FORMAT_VALUE(name, Type) PixelFormat::name,
inline constexpr PixelFormat kPixelFormats[] = {SORTLAST_PIXEL_FORMATS(SORTLAST_FORMAT_VALUE)};
#undef SORTLAST_FORMAT_VALUE

// The user-facing name of a format ("ga64", ...), and the reverse; parse throws on an unknown name.
std::string_view format_name(PixelFormat format);
PixelFormat parse_format(std::string_view name);
// Every format's name in enumerator order, for messages: "rgba32, ga64, ga32, rgba8 or rgbaz32".
std::string format_names();
std::size_t format_bytes(PixelFormat format);
int format_channels(PixelFormat format);
// The NumPy name of a format's channel type: "float32", "float64" or "uint8".
std::string_view channel_type_name(PixelFormat format);

template <class P> struct FormatOf;
#define SORTLAST_FORMAT_OF(name, Type) \
  template <>                          \
  struct FormatOf<Type> {              \
    static constexpr PixelFormat value = PixelFormat::name; \
  };
SORTLAST_PIXEL_FORMATS(SORTLAST_FORMAT_OF)
#undef SORTLAST_FORMAT_OF
template <>
struct FormatOf<RGBA8Floor> {
  static constexpr PixelFormat value = PixelFormat::rgba8;
};

// The 8-bit pixel types (RGBA8 and RGBA8Floor), which share the vector "over" kernels.
template <class P>
inline constexpr bool is_rgba8 = std::is_same_v<P, RGBA8> || std::is_same_v<P, RGBA8Floor>;

// How two pixels combine: `over` in visibility order (the colour formats), or `depth`, where the
// nearer fragment wins and the order only breaks ties (rgbaz32). Each format has exactly one.
enum class Operator { over, depth };

// "over" or "depth", and the reverse; parse throws std::invalid_argument on another name.
std::string_view operator_name(Operator op);
Operator parse_operator(std::string_view name);

// The operator pixels of type P (or of `format`) are composited with.
template <class P>
inline constexpr Operator operator_of = Operator::over;
template <>
inline constexpr Operator operator_of<RGBAZ32> = Operator::depth;
Operator format_operator(PixelFormat format);

// Throws std::invalid_argument naming both when `op` is not the operator of `format` (depth
// needs rgbaz32 pixels, and rgbaz32 pixels need depth).
void check_operator(Operator op, PixelFormat format);

// Calls f(P{}) with the pixel type of `format`, so that templated code can be reached from a
// run-time format choice.
template <class F>
decltype(auto) visit_format(PixelFormat format, F&& f) {
#define SORTLAST_FORMAT_CASE(name, Type) \
  case PixelFormat::name: return f(Type{});
  switch (format) { SORTLAST_PIXEL_FORMATS(SORTLAST_FORMAT_CASE) }
#undef SORTLAST_FORMAT_CASE
  return f(RGBA32{});
}

// True when all `n` pixels from `p` on are blank: every channel exactly zero (+0 or -0; NaN is
// not blank). Tested on the channels' bits rather than with floating-point compares (the same
// test, several times faster), and by or-ing all of them instead of stopping at the first
// non-blank pixel. Floating-point channels are read as words of their bits, each shifted left by
// one to drop its sign bit, in chunks of 256 bytes copied into a local array: a loop of fixed
// length over plain words, which the compiler turns into vector ORs (SSE2 on any x86-64).
// Written over the pixels' channels, it stayed one scalar OR per channel, which made the blank
// search a quarter slower than reading the memory (bounding_rect on 768² images).
template <class T, int N>
inline bool all_blank(const Pixel<T, N>* p, std::int64_t n) {
  if constexpr (std::is_floating_point_v<T>) {
    using Bits = std::conditional_t<sizeof(T) == 4, std::uint32_t, std::uint64_t>;
    static_assert(sizeof(Bits) == sizeof(T) && sizeof(Pixel<T, N>) == N * sizeof(T), "pixels are their channels");
    constexpr auto kWord = static_cast<std::int64_t>(sizeof(Bits));
    constexpr std::int64_t kChunk = 256 / kWord;
    const auto* bytes = reinterpret_cast<const unsigned char*>(p);
    const std::int64_t words = n * N;
    Bits any = 0;
    std::int64_t i = 0;
    for (; i + kChunk <= words; i += kChunk) {
      Bits chunk[kChunk];
      std::memcpy(chunk, bytes + i * kWord, sizeof chunk);
      for (std::int64_t j = 0; j < kChunk; ++j) any |= static_cast<Bits>(chunk[j] << 1);
    }
    for (; i < words; ++i) {
      Bits word;
      std::memcpy(&word, bytes + i * kWord, sizeof word);
      any |= static_cast<Bits>(word << 1);
    }
    return any == 0;
  } else {
    T any = 0;
    for (std::int64_t i = 0; i < n; ++i)
      for (int c = 0; c < N; ++c) any |= p[i].c[c];
    return any == 0;
  }
}

// True when every channel of `p` is exactly zero.
template <class T, int N>
inline bool is_blank(const Pixel<T, N>& p) {
  return all_blank(&p, 1);
}

// True when `p` is a blank depth pixel: opacity 0 or depth +inf. A NaN depth counts as +inf, so
// that the depth operator orders every pair of pixels (the inputs' checks refuse NaN anyway).
inline bool is_blank(const RGBAZ32& p) {
  return p.c[3] == 0.0f || !(p.c[4] < std::numeric_limits<float>::infinity());
}

// True when all `n` depth pixels from `p` on are blank, without stopping early (as above).
inline bool all_blank(const RGBAZ32* p, std::int64_t n) {
  bool all = true;
  for (std::int64_t i = 0; i < n; ++i) all &= is_blank(p[i]);
  return all;
}

// Pixels tested at once by the searches below: 256 bytes.
template <class P>
inline constexpr std::int64_t kBlankBlock = 256 / static_cast<std::int64_t>(sizeof(P));

// The index of the first non-blank pixel among the `n` pixels p[0], p[step], p[2 step], ..., or
// n if all are blank. Tests whole blocks of memory first where a block holds at least four of the
// pixels (the pixels in between must be readable; blankness of the block implies theirs), then
// goes pixel by pixel.
template <class P>
inline std::int64_t first_nonblank(const P* p, std::int64_t n, std::int64_t step = 1) {
  std::int64_t i = 0;
  const std::int64_t per_block = kBlankBlock<P> / step;
  if (per_block >= 4) {
    const std::int64_t span = (per_block - 1) * step + 1;
    while (i + per_block <= n && all_blank(p + i * step, span)) i += per_block;
  }
  while (i < n && is_blank(p[i * step])) ++i;
  return i;
}

// One past the index of the last non-blank pixel among `n` contiguous pixels from `p` on, or 0
// if all are blank.
template <class P>
inline std::int64_t end_of_nonblank(const P* p, std::int64_t n) {
  constexpr std::int64_t block = kBlankBlock<P>;
  std::int64_t end = n;
  while (end - block >= 0 && all_blank(p + end - block, block)) end -= block;
  while (end > 0 && is_blank(p[end - 1])) --end;
  return end;
}

// The index of the first blank pixel among p[0], p[step], ..., p[(n - 1) step], or n if none is.
template <class P>
inline std::int64_t first_blank(const P* p, std::int64_t n, std::int64_t step = 1) {
  std::int64_t i = 0;
  while (i < n && !is_blank(p[i * step])) ++i;
  return i;
}

// front over back = front + (1 - front.alpha) * back, channel by channel.
template <class T, int N>
inline Pixel<T, N> over(const Pixel<T, N>& front, const Pixel<T, N>& back) {
  Pixel<T, N> out;
  const T transmit = T(1) - front.c[N - 1];
  for (int i = 0; i < N; ++i) out.c[i] = front.c[i] + transmit * back.c[i];
  return out;
}

// The bias of the 8-bit "over" below: with s = (255 - front.alpha) * back + bias,
// (s + (s >> 8)) >> 8 is round(product / 255) for bias 128 and floor(product / 255) for bias 1
// (both exact for every product of two bytes).
template <class P>
inline constexpr std::uint16_t kOverBias = std::is_same_v<P, RGBA8Floor> ? 1 : 128;

// 8-bit channels: front + round((255 - front.alpha) * back / 255) (RGBA8), or rounded down
// (RGBA8Floor); the sum saturates at 255, which only inputs that are not premultiplied reach.
template <class P>
inline P over8(const P& front, const P& back) {
  // 16-bit arithmetic throughout (255 * 255 + 128 + 254 < 65536), which vectorises well.
  P out;
  const std::uint16_t transmit = static_cast<std::uint16_t>(255u - front.c[3]);
  for (int i = 0; i < 4; ++i) {
    const auto scaled = static_cast<std::uint16_t>(transmit * back.c[i] + kOverBias<P>);
    const auto v = static_cast<std::uint16_t>(front.c[i] + ((scaled + (scaled >> 8)) >> 8));
    out.c[i] = static_cast<std::uint8_t>(v > 255u ? 255u : v);
  }
  return out;
}
template <>
inline RGBA8 over(const RGBA8& front, const RGBA8& back) {
  return over8(front, back);
}
inline RGBA8Floor over(const RGBA8Floor& front, const RGBA8Floor& back) { return over8(front, back); }

// The depth operator: the nearer of two depth pixels, `front` (the one earlier in the order, by
// default the lower rank) on equal depths. A blank pixel never wins over a non-blank one, so
// skipping blank pixels changes nothing, as with over.
inline RGBAZ32 nearest(const RGBAZ32& front, const RGBAZ32& back) {
  if (is_blank(back)) return front;
  if (is_blank(front)) return back;
  return back.c[4] < front.c[4] ? back : front;
}

// front combined with back under the operator of P: over for the colour formats, nearest for
// rgbaz32. The one function the decoders and references combine pixels with.
template <class P>
inline P composite_pixels(const P& front, const P& back) {
  if constexpr (operator_of<P> == Operator::depth) return nearest(front, back);
  else return over(front, back);
}

// Writes every blank one of the `n` depth pixels from `p` on as all-zero bytes, the form blank
// pixels take inside the compositor (so that every method's result is the same to the bit).
// Writes nothing where a pixel is already zero, so untouched zero pages stay untouched.
inline void clear_blank_pixels(RGBAZ32* p, std::int64_t n) {
  for (std::int64_t i = 0; i < n; ++i) {
    if (!is_blank(p[i])) continue;
    std::uint32_t bits = 0;
    for (float v : p[i].c) bits |= std::bit_cast<std::uint32_t>(v);  // -0 is not all-zero bytes
    if (bits != 0) p[i] = RGBAZ32{};
  }
}

// Writes every blank one of the `n` depth pixels from `p` on as (0, 0, 0, 0, +inf): no colour at
// the background depth, the form callers are given.
inline void mark_background(RGBAZ32* p, std::int64_t n) {
  for (std::int64_t i = 0; i < n; ++i)
    if (is_blank(p[i])) p[i] = RGBAZ32{{0.0f, 0.0f, 0.0f, 0.0f, std::numeric_limits<float>::infinity()}};
}

}  // namespace sortlast
