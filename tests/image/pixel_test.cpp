#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "sortlast/image/image.hpp"
#include "sortlast/image/over_rgba8.hpp"

namespace sortlast {
namespace {

// Runs `kernel` of over_rgba8 on `front` x `back` both ways and compares every pixel with the
// scalar over of P (RGBA8 or RGBA8Floor), from a source at byte offset 1 (unaligned).
template <class P>
void expect_kernel_matches_scalar(OverKernel kernel, const std::vector<P>& front, const std::vector<P>& back,
                                  const char* what) {
  std::vector<std::byte> src(4 * front.size() + 1);
  if (!front.empty()) std::memcpy(src.data() + 1, front.data(), 4 * front.size());  // none for an empty tail
  std::vector<P> in_front = back, behind = back;
  over_rgba8(in_front.data(), src.data() + 1, front.size(), true, kernel);
  over_rgba8(behind.data(), src.data() + 1, front.size(), false, kernel);
  for (std::size_t i = 0; i < front.size(); ++i) {
    ASSERT_EQ(in_front[i], over(front[i], back[i])) << what << " pixel " << i;
    ASSERT_EQ(behind[i], over(back[i], front[i])) << what << " pixel " << i;
  }
}

template <class P>
P eight(std::uint8_t a, std::uint8_t b, std::uint8_t c, std::uint8_t d) {
  P p{};
  p.c[0] = a;
  p.c[1] = b;
  p.c[2] = c;
  p.c[3] = d;
  return p;
}

// The vector kernels equal the scalar one bit for bit, for both roundings: every (front alpha,
// front channel, back channel) triple once (2^24 pixels, premultiplied or not), random pixels
// with 0 and 255 made common, and every run length up to 40 (the scalar tails).
template <class P>
void vector_kernels_equal_the_scalar_kernel() {
  for (OverKernel kernel : {OverKernel::best, OverKernel::sse2, OverKernel::avx2}) {
    std::vector<P> front(256 * 256), back(256 * 256);
    for (int a = 0; a < 256; ++a) {
      for (int c = 0; c < 256; ++c)
        for (int b = 0; b < 256; ++b) {
          const auto i = static_cast<std::size_t>(c * 256 + b);
          const auto u8 = [](int v) { return static_cast<std::uint8_t>(v & 0xff); };
          front[i] = eight<P>(u8(c), u8(255 - c), u8(c ^ 0x5a), u8(a));
          back[i] = eight<P>(u8(b), u8(b ^ 0xa5), u8(255 - b), u8(b));
        }
      expect_kernel_matches_scalar(kernel, front, back, "exhaustive");
      if (::testing::Test::HasFatalFailure()) return;
    }
    std::mt19937 rng(7);
    const auto channel = [&] {
      const auto r = rng() % 10;
      return static_cast<std::uint8_t>(r == 0 ? 0 : r == 1 ? 255 : rng() % 256);
    };
    for (std::size_t n = 0; n <= 40; ++n) {
      std::vector<P> f(n), b(n);
      for (std::size_t i = 0; i < n; ++i) {
        f[i] = eight<P>(channel(), channel(), channel(), channel());
        b[i] = eight<P>(channel(), channel(), channel(), channel());
      }
      expect_kernel_matches_scalar(kernel, f, b, "random");
    }
  }
}

TEST(Over, Rgba8VectorKernelsEqualTheScalarKernelExactly) { vector_kernels_equal_the_scalar_kernel<RGBA8>(); }
TEST(Over, Rgba8FloorVectorKernelsEqualTheScalarKernelExactly) { vector_kernels_equal_the_scalar_kernel<RGBA8Floor>(); }

// Rounded down: front + floor((255 - front.alpha) * back / 255) for every pair of bytes, where
// rounding to nearest gives the nearest value.
TEST(Over, Rgba8FloorRoundsDownAndRgba8ToNearest) {
  for (int a = 0; a < 256; ++a)
    for (int b = 0; b < 256; ++b) {
      const auto front = static_cast<std::uint8_t>(a / 3), alpha = static_cast<std::uint8_t>(a);
      const auto back = static_cast<std::uint8_t>(b);
      const int t = (255 - a) * b;
      const RGBA8Floor down = over(eight<RGBA8Floor>(front, 0, 0, alpha), eight<RGBA8Floor>(back, 0, 0, 0));
      const RGBA8 near = over(eight<RGBA8>(front, 0, 0, alpha), eight<RGBA8>(back, 0, 0, 0));
      ASSERT_EQ(down.c[0], std::min(255, front + t / 255)) << a << " " << b;
      ASSERT_EQ(near.c[0], std::min(255, front + (t + 127) / 255)) << a << " " << b;
    }
}

TEST(Over, FloatFollowsTheFormula) {
  const RGBA32 front{{0.2f, 0.1f, 0.0f, 0.4f}}, back{{0.5f, 0.5f, 0.5f, 1.0f}};
  const RGBA32 out = over(front, back);
  EXPECT_FLOAT_EQ(out.c[0], 0.2f + 0.6f * 0.5f);
  EXPECT_FLOAT_EQ(out.c[1], 0.1f + 0.6f * 0.5f);
  EXPECT_FLOAT_EQ(out.c[2], 0.6f * 0.5f);
  EXPECT_FLOAT_EQ(out.c[3], 0.4f + 0.6f * 1.0f);
}

TEST(Over, BlankIsTheIdentityOnBothSides) {
  const GA64 p{{0.3, 0.7}}, blank{};
  EXPECT_EQ(over(blank, p), p);
  EXPECT_EQ(over(p, blank), p);
  const RGBA8 q{{10, 20, 30, 40}}, blank8{};
  EXPECT_EQ(over(blank8, q), q);
  EXPECT_EQ(over(q, blank8), q);
}

TEST(Over, Rgba8RoundsToNearest) {
  const RGBA8 front{{0, 0, 0, 128}}, back{{255, 100, 1, 255}};
  const RGBA8 out = over(front, back);
  EXPECT_EQ(out.c[0], 127);  // 127 * 255 / 255
  EXPECT_EQ(out.c[1], 50);   // 127 * 100 / 255 = 49.8
  EXPECT_EQ(out.c[2], 0);    // 127 / 255 = 0.498
  EXPECT_EQ(out.c[3], 255);  // 128 + 127
  const RGBA8 opaque{{9, 8, 7, 255}};
  EXPECT_EQ(over(opaque, back), opaque);
}

TEST(Blank, OnlyAllZeroIsBlank) {
  EXPECT_TRUE(is_blank(GA64{}));
  EXPECT_FALSE(is_blank(GA64{{0.0, 1e-300}}));
  EXPECT_FALSE(is_blank(RGBA32{{1e-30f, 0, 0, 0}}));
  EXPECT_FALSE(is_blank(RGBA8{{0, 0, 1, 0}}));
  EXPECT_TRUE(is_blank(RGBA32{{-0.0f, 0, -0.0f, 0}}));  // -0 equals 0
  EXPECT_TRUE(is_blank(GA64{{-0.0, -0.0}}));
  EXPECT_FALSE(is_blank(RGBA32{{0, 0, 0, std::numeric_limits<float>::denorm_min()}}));
  EXPECT_FALSE(is_blank(GA32{{std::numeric_limits<float>::quiet_NaN(), 0}}));
  EXPECT_FALSE(is_blank(GA64{{-std::numeric_limits<double>::infinity(), 0}}));
  EXPECT_FALSE(is_blank(RGBA8{{0, 0, 0, 128}}));
}

TEST(Formats, NamesAndSizes) {
  for (const char* name : {"ga64", "rgba32", "ga32", "rgba8"}) EXPECT_EQ(format_name(parse_format(name)), name);
  EXPECT_EQ(format_bytes(PixelFormat::ga64), 16u);
  EXPECT_EQ(format_bytes(PixelFormat::rgba8), 4u);
  EXPECT_EQ(format_channels(PixelFormat::ga32), 2);
  EXPECT_THROW(parse_format("rgb"), std::invalid_argument);
}

TEST(BoundingRect, CoversExactlyTheNonBlankPixels) {
  Image<GA32> image(10, 7);
  EXPECT_TRUE(bounding_rect(image).empty());
  image.at(3, 2) = GA32{{0.5f, 0.5f}};
  EXPECT_EQ(bounding_rect(image), (Rect{3, 2, 4, 3}));
  image.at(8, 6) = GA32{{0.0f, 0.1f}};
  image.at(1, 4) = GA32{{0.1f, 0.0f}};
  EXPECT_EQ(bounding_rect(image), (Rect{1, 2, 9, 7}));
  EXPECT_EQ(bounding_rect(image, Rect{0, 0, 5, 5}), (Rect{1, 2, 4, 5}));
  EXPECT_TRUE(bounding_rect(image, Rect{4, 0, 8, 6}).empty());
}

// The block searches against a pixel-by-pixel loop, on rows of blank pixels with a few
// non-blank ones (including -0 channels, which are blank, and NaN, which is not), at lengths and
// offsets around the block size and at the strides the interleaved schedule uses.
template <class P>
void check_searches_against_loops() {
  using T = typename P::channel_type;
  std::mt19937 rng(7);
  const std::int64_t block = kBlankBlock<P>;
  for (const std::int64_t n : {std::int64_t{0}, std::int64_t{1}, block - 1, block, block + 1, 5 * block + 3}) {
    for (const std::int64_t step : {1, 2, 3, 8, 64}) {
      for (int trial = 0; trial < 40; ++trial) {
        std::vector<P> row(static_cast<std::size_t>(std::max<std::int64_t>(1, (n - 1) * step + 1)));
        for (P& q : row) {
          const auto roll = rng() % 100;
          if constexpr (std::is_floating_point_v<T>) {
            if (roll < 20) q.c[0] = T(-0.0);
            if (roll == 20) q.c[P::channels - 1] = std::numeric_limits<T>::quiet_NaN();
          }
          if (roll > 100 - static_cast<unsigned>(trial)) q.c[rng() % P::channels] = T(1);
        }
        std::int64_t first = 0, blank = 0, end = 0;
        while (first < n && is_blank(row[static_cast<std::size_t>(first * step)])) ++first;
        while (blank < n && !is_blank(row[static_cast<std::size_t>(blank * step)])) ++blank;
        for (std::int64_t i = 0; i < n; ++i)
          if (step == 1 && !is_blank(row[static_cast<std::size_t>(i)])) end = i + 1;
        EXPECT_EQ(first_nonblank(row.data(), n, step), first) << "n " << n << " step " << step;
        EXPECT_EQ(first_blank(row.data(), n, step), blank) << "n " << n << " step " << step;
        if (step == 1) {
          EXPECT_EQ(end_of_nonblank(row.data(), n), end) << "n " << n;
        }
      }
    }
  }
}

TEST(Blank, BlockSearchesAgreeWithPixelLoops) {
  check_searches_against_loops<GA64>();
  check_searches_against_loops<RGBA32>();
  check_searches_against_loops<GA32>();
  check_searches_against_loops<RGBA8>();
}

TEST(BoundingRect, AgreesWithAPixelLoopOnWideRows) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 20; ++trial) {
    Image<RGBA32> image(300, 40);
    Rect expected{};
    for (int k = 0; k < trial; ++k) {
      const std::int64_t x = rng() % 300, y = rng() % 40;
      image.at(x, y).c[rng() % 4] = 0.25f;
      expected = unite(expected, Rect{x, y, x + 1, y + 1});
    }
    image.at(150, 20).c[0] = -0.0f;  // blank
    EXPECT_EQ(bounding_rect(image), expected) << "trial " << trial;
  }
}

TEST(ImageTest, RefusesSizesThatOverflow) {
  EXPECT_THROW(Image<RGBA32>(-1, 4), std::invalid_argument);
  EXPECT_THROW(Image<RGBA32>(INT64_C(1) << 40, INT64_C(1) << 40), std::invalid_argument);
}

}  // namespace
}  // namespace sortlast
