// "over" on a run of contiguous 8-bit pixels (RGBA8, or RGBA8Floor) with vector instructions
// (SSE2 on every x86-64, AVX2 where the processor has it, chosen once at run time), bit for bit
// the scalar over of pixel.hpp; other processors run that scalar kernel.
//
// Per channel, in 16-bit lanes: with s = (255 - front.alpha) * back + bias (kOverBias: 128 to
// round, 1 to round down; at most 65153), the quotient by 255 is (s + (s >> 8)) >> 8 =
// (s * 257) >> 16, one high-half multiply; the sum front + that saturates at 255 exactly as the
// scalar kernel clamps.
#pragma once

#include <cstddef>

#include "sortlast/image/pixel.hpp"

#if defined(__x86_64__) && defined(__SSE2__) && (defined(__GNUC__) || defined(__clang__))
#include <immintrin.h>
#define SORTLAST_OVER_RGBA8_X86 1
#else
#define SORTLAST_OVER_RGBA8_X86 0
#endif

namespace sortlast {
namespace detail {

// dst[i] = front over back for n pixels, front and back read as 4 bytes per pixel at any
// alignment; `in_front` says whether the incoming pixels `src` are the front or the back.
template <bool in_front, class P>
void over_rgba8_scalar(P* dst, const std::byte* src, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    P in;
    for (int c = 0; c < 4; ++c) in.c[c] = std::to_integer<std::uint8_t>(src[4 * i + static_cast<std::size_t>(c)]);
    dst[i] = in_front ? over(in, dst[i]) : over(dst[i], in);
  }
}

template <class P>
void over_rgba8_scalar(P* dst, const std::byte* src, std::size_t n, bool in_front) {
  return in_front ? over_rgba8_scalar<true>(dst, src, n) : over_rgba8_scalar<false>(dst, src, n);
}

#if SORTLAST_OVER_RGBA8_X86

template <std::uint16_t bias16>
inline __m128i over_rgba8_x4(__m128i front, __m128i back) {
  const __m128i zero = _mm_setzero_si128();
  const __m128i transmit8 = _mm_xor_si128(front, _mm_set1_epi8(-1));  // 255 - every channel
  __m128i t_lo = _mm_unpacklo_epi8(transmit8, zero);
  __m128i t_hi = _mm_unpackhi_epi8(transmit8, zero);
  t_lo = _mm_shufflehi_epi16(_mm_shufflelo_epi16(t_lo, 0xff), 0xff);  // 255 - alpha in all 4 lanes
  t_hi = _mm_shufflehi_epi16(_mm_shufflelo_epi16(t_hi, 0xff), 0xff);
  const __m128i bias = _mm_set1_epi16(static_cast<short>(bias16));
  const __m128i m257 = _mm_set1_epi16(257);
  const __m128i s_lo = _mm_add_epi16(_mm_mullo_epi16(t_lo, _mm_unpacklo_epi8(back, zero)), bias);
  const __m128i s_hi = _mm_add_epi16(_mm_mullo_epi16(t_hi, _mm_unpackhi_epi8(back, zero)), bias);
  const __m128i q = _mm_packus_epi16(_mm_mulhi_epu16(s_lo, m257), _mm_mulhi_epu16(s_hi, m257));
  return _mm_adds_epu8(front, q);
}

template <class P>
inline void over_rgba8_sse2(P* dst, const std::byte* src, std::size_t n, bool in_front) {
  constexpr std::uint16_t b = kOverBias<P>;
  std::size_t i = 0;
  for (; i + 4 <= n; i += 4) {
    auto* d = reinterpret_cast<__m128i*>(dst + i);
    const __m128i in = _mm_loadu_si128(reinterpret_cast<const __m128i*>(src + 4 * i));
    const __m128i mine = _mm_loadu_si128(d);
    _mm_storeu_si128(d, in_front ? over_rgba8_x4<b>(in, mine) : over_rgba8_x4<b>(mine, in));
  }
  over_rgba8_scalar(dst + i, src + 4 * i, n - i, in_front);
}

template <std::uint16_t bias16>
__attribute__((target("avx2"))) inline __m256i over_rgba8_x8(__m256i front, __m256i back) {
  // The SSE2 kernel on both 128-bit lanes: unpack, shuffle and pack all work lane by lane.
  const __m256i zero = _mm256_setzero_si256();
  const __m256i transmit8 = _mm256_xor_si256(front, _mm256_set1_epi8(-1));
  __m256i t_lo = _mm256_unpacklo_epi8(transmit8, zero);
  __m256i t_hi = _mm256_unpackhi_epi8(transmit8, zero);
  t_lo = _mm256_shufflehi_epi16(_mm256_shufflelo_epi16(t_lo, 0xff), 0xff);
  t_hi = _mm256_shufflehi_epi16(_mm256_shufflelo_epi16(t_hi, 0xff), 0xff);
  const __m256i bias = _mm256_set1_epi16(static_cast<short>(bias16));
  const __m256i m257 = _mm256_set1_epi16(257);
  const __m256i s_lo = _mm256_add_epi16(_mm256_mullo_epi16(t_lo, _mm256_unpacklo_epi8(back, zero)), bias);
  const __m256i s_hi = _mm256_add_epi16(_mm256_mullo_epi16(t_hi, _mm256_unpackhi_epi8(back, zero)), bias);
  const __m256i q = _mm256_packus_epi16(_mm256_mulhi_epu16(s_lo, m257), _mm256_mulhi_epu16(s_hi, m257));
  return _mm256_adds_epu8(front, q);
}

template <class P>
__attribute__((target("avx2"))) inline void over_rgba8_avx2(P* dst, const std::byte* src, std::size_t n,
                                                            bool in_front) {
  constexpr std::uint16_t b = kOverBias<P>;
  std::size_t i = 0;
  for (; i + 8 <= n; i += 8) {
    auto* d = reinterpret_cast<__m256i*>(dst + i);
    const __m256i in = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(src + 4 * i));
    const __m256i mine = _mm256_loadu_si256(d);
    _mm256_storeu_si256(d, in_front ? over_rgba8_x8<b>(in, mine) : over_rgba8_x8<b>(mine, in));
  }
  over_rgba8_sse2(dst + i, src + 4 * i, n - i, in_front);
}

inline bool has_avx2() {
  static const bool yes = __builtin_cpu_supports("avx2");
  return yes;
}

#endif

}  // namespace detail

// Which kernel over_rgba8 runs: the fastest the processor supports, or a named one (for tests).
enum class OverKernel { best, scalar, sse2, avx2 };

// dst[i] = src[i] over dst[i] when `incoming_in_front`, else dst[i] over src[i], for the n
// pixels from dst on, reading the n incoming pixels as 4 bytes each from `src` (any alignment).
// A kernel the processor lacks falls back to the next narrower one.
template <class P>
inline void over_rgba8(P* dst, const std::byte* src, std::size_t n, bool incoming_in_front,
                       OverKernel kernel = OverKernel::best) {
  static_assert(is_rgba8<P>);
#if SORTLAST_OVER_RGBA8_X86
  if (kernel == OverKernel::scalar) return detail::over_rgba8_scalar(dst, src, n, incoming_in_front);
  if ((kernel == OverKernel::best || kernel == OverKernel::avx2) && detail::has_avx2())
    return detail::over_rgba8_avx2(dst, src, n, incoming_in_front);
  return detail::over_rgba8_sse2(dst, src, n, incoming_in_front);
#else
  (void)kernel;
  detail::over_rgba8_scalar(dst, src, n, incoming_in_front);
#endif
}

}  // namespace sortlast
