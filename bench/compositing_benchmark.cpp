// Throughput of the compositing kernels on a 768 x 768 image, next to memcpy of the same bytes:
// the "over" operator on two dense images, and each encoder and decoder on a sparse subimage.
// Run: build/bin/compositing_benchmark (see docs/performance.md for the figures and how to read them).
#include <benchmark/benchmark.h>

#include <cstring>

#include "sortlast/encode/encoding.hpp"
#include "test_images.hpp"

namespace sortlast {
namespace {

constexpr std::int64_t kSide = 768;

template <class P>
Image<P> full_image(std::uint32_t seed) {
  Image<P> image(kSide, kSide);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(0.05, 0.95);
  for (P& p : image.pixels()) p = testing::make_pixel<P>(unit(rng), unit(rng));
  return image;
}

template <class P>
void bytes_processed(benchmark::State& state, std::int64_t pixels) {
  state.SetBytesProcessed(state.iterations() * pixels * static_cast<std::int64_t>(sizeof(P)));
}

// The baseline: copying one image's bytes.
template <class P>
void BM_Memcpy(benchmark::State& state) {
  const Image<P> src = full_image<P>(1);
  Image<P> dst(kSide, kSide);
  for (auto _ : state) {
    std::memcpy(dst.data(), src.data(), src.pixels().size() * sizeof(P));
    benchmark::DoNotOptimize(dst.data());
    benchmark::ClobberMemory();
  }
  bytes_processed<P>(state, src.pixel_count());
}

// dst = src over dst on every pixel of two dense images, through the same kernel the decoders use.
template <class P>
void BM_OverDense(benchmark::State& state) {
  const Image<P> src = full_image<P>(1);
  Image<P> dst = full_image<P>(2);
  const Image<P> start = dst;
  const auto* bytes = reinterpret_cast<const std::byte*>(src.data());
  for (auto _ : state) {
    combine_span<P, P, Combine::incoming_in_front>(dst.data(), Span{0, dst.pixel_count(), 1}, bytes);
    benchmark::DoNotOptimize(dst.data());
    benchmark::ClobberMemory();
  }
  bytes_processed<P>(state, src.pixel_count());
}

// Encoding the right half of a sparse subimage (the first stage of binary-swap).
template <class P>
void BM_Encode(benchmark::State& state) {
  const auto kind = static_cast<EncodingKind>(state.range(0));
  const Image<P> image = testing::random_sparse_image<P>(kSide, kSide, 5);
  const Region half{{kSide / 2, 0, kSide, kSide}, 0, 1};
  const Rect bounds = bounding_rect(image);
  Bytes out;
  for (auto _ : state) {
    out.clear();
    encode(kind, image, half, bounds, out);
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["message_bytes"] = static_cast<double>(out.size());
  bytes_processed<P>(state, pixel_count(half, kSide));
  state.SetLabel(std::string(encoding_name(kind)));
}

// Decoding that message and compositing it behind a dense half.
template <class P>
void BM_DecodeComposite(benchmark::State& state) {
  const auto kind = static_cast<EncodingKind>(state.range(0));
  const Image<P> image = testing::random_sparse_image<P>(kSide, kSide, 5);
  const Region half{{kSide / 2, 0, kSide, kSide}, 0, 1};
  Bytes message;
  encode(kind, image, half, bounding_rect(image), message);
  Image<P> local = full_image<P>(3);
  for (auto _ : state) {
    decode(kind, message, local, half, Combine::incoming_behind);
    benchmark::DoNotOptimize(local.data());
    benchmark::ClobberMemory();
  }
  bytes_processed<P>(state, pixel_count(half, kSide));
  state.SetLabel(std::string(encoding_name(kind)));
}

// The rgba8 "over" kernels one by one (0 scalar, 1 SSE2, 2 AVX2), as BM_OverDense<RGBA8> runs
// the best of them.
void BM_OverRgba8Kernel(benchmark::State& state) {
  const OverKernel kernels[] = {OverKernel::scalar, OverKernel::sse2, OverKernel::avx2};
  const OverKernel kernel = kernels[state.range(0)];
  const Image<RGBA8> src = full_image<RGBA8>(1);
  Image<RGBA8> dst = full_image<RGBA8>(2);
  const auto* bytes = reinterpret_cast<const std::byte*>(src.data());
  for (auto _ : state) {
    over_rgba8(dst.data(), bytes, static_cast<std::size_t>(dst.pixel_count()), true, kernel);
    benchmark::DoNotOptimize(dst.data());
    benchmark::ClobberMemory();
  }
  state.SetLabel(kernel == OverKernel::scalar ? "scalar" : kernel == OverKernel::sse2 ? "sse2" : "avx2");
  bytes_processed<RGBA8>(state, src.pixel_count());
}

void encodings(benchmark::internal::Benchmark* b) {
  for (int k = 0; k < 4; ++k) b->Arg(k);
}

BENCHMARK(BM_Memcpy<GA64>);
BENCHMARK(BM_OverDense<GA64>);
BENCHMARK(BM_Memcpy<RGBA32>);
BENCHMARK(BM_OverDense<RGBA32>);
BENCHMARK(BM_Memcpy<GA32>);
BENCHMARK(BM_OverDense<GA32>);
BENCHMARK(BM_Memcpy<RGBA8>);
BENCHMARK(BM_OverDense<RGBA8>);
BENCHMARK(BM_OverRgba8Kernel)->DenseRange(0, 2);
BENCHMARK(BM_Encode<GA64>)->Apply(encodings);
BENCHMARK(BM_DecodeComposite<GA64>)->Apply(encodings);
BENCHMARK(BM_Encode<RGBA32>)->Apply(encodings);
BENCHMARK(BM_DecodeComposite<RGBA32>)->Apply(encodings);

}  // namespace
}  // namespace sortlast

BENCHMARK_MAIN();
