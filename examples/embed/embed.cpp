// sortlast's C++ API on a split communicator: the ranks split into two halves, and each half
// composites its own image twice with one compositor over a background colour: first gathered
// on its first rank in a shuffled order, then kept distributed (each rank checks its own piece).
// Results are checked against "over" computed here front to back; exits non-zero if any is wrong.
#include <mpi.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <vector>

#include <sortlast/sortlast.hpp>

namespace {

constexpr int kWidth = 41, kHeight = 29;
using Rgba = std::array<float, 4>;

// The premultiplied pixel (x, y) that rank `r` of half `half` draws: a disc per rank, half
// transparent, blank outside it.
Rgba draw(int r, int half, int x, int y) {
  const float dx = static_cast<float>(x - 6 - 4 * r), dy = static_cast<float>(y - 8 - 2 * r);
  if (dx * dx + dy * dy > 64.0f) return {0, 0, 0, 0};
  const float a = 0.5f;
  return {a * static_cast<float>(r % 3) / 2.0f, a * static_cast<float>(half), a * 0.75f, a};
}

// "over" of the ranks of `order` (front first), then over `background`, at pixel (x, y).
Rgba expected(const std::vector<int>& order, int half, const Rgba& background, int x, int y) {
  Rgba acc{0, 0, 0, 0};
  for (int r : order) {
    const Rgba p = draw(r, half, x, y);
    const float transmit = 1.0f - acc[3];
    for (int c = 0; c < 4; ++c) acc[c] += transmit * p[c];
  }
  const float transmit = 1.0f - acc[3];
  for (int c = 0; c < 4; ++c) acc[c] += transmit * background[c];
  return acc;
}

// The largest difference from the expected image over the pixels of `frame.region`.
float check(const sortlast::api::Frame& frame, const std::vector<int>& order, int half, const Rgba& background) {
  const std::span<const float> got = frame.pixels_as<float>();
  const sortlast::api::Region& r = frame.region;
  float worst = 0;
  for (std::int64_t y = r.y0; y < r.y1; ++y)
    for (std::int64_t x = r.x0; x < r.x1; ++x) {
      const std::int64_t i = y * frame.width + x;
      if ((r.rows ? y : i) % r.stride != r.phase) continue;
      const Rgba want = expected(order, half, background, static_cast<int>(x), static_cast<int>(y));
      for (std::size_t c = 0; c < 4; ++c)
        worst = std::max(worst, std::abs(got[static_cast<std::size_t>(4 * i) + c] - want[c]));
    }
  return worst;
}

int run(MPI_Comm world) {
  int world_rank = 0, world_size = 0;
  MPI_Comm_rank(world, &world_rank);
  MPI_Comm_size(world, &world_size);
  const int half = world_rank < world_size / 2 ? 0 : 1;
  MPI_Comm comm;
  MPI_Comm_split(world, half, world_rank, &comm);
  int failed = 0;
  try {
    const Rgba background{0.0f, 0.0f, 0.1f, 1.0f};
    sortlast::api::Compositor compositor(comm, kWidth, kHeight, sortlast::api::PixelFormat::rgba32,
                                         {.method = "radixk-brc", .background = {0.0, 0.0, 0.1, 1.0}});
    const int rank = compositor.rank(), ranks = compositor.size();
    std::vector<float> mine(std::size_t{4} * kWidth * kHeight);
    for (int y = 0; y < kHeight; ++y)
      for (int x = 0; x < kWidth; ++x)
        std::ranges::copy(draw(rank, half, x, y), mine.begin() + 4 * (y * kWidth + x));

    std::vector<int> shuffled(static_cast<std::size_t>(ranks));
    for (int k = 0; k < ranks; ++k) shuffled[static_cast<std::size_t>(k)] = (2 * k + 1) % ranks;
    if (ranks % 2 == 0) std::iota(shuffled.rbegin(), shuffled.rend(), 0);  // 2k+1 is no permutation then

    // Frame 1: the whole image on rank 0 of the half.
    sortlast::api::Frame frame = compositor.composite(std::span<const float>(mine), shuffled, {.root = 0});
    if (rank == 0) {
      const float worst = check(frame, shuffled, half, background);
      std::printf("C++, half %d of %d ranks, %s, gathered: largest difference %g\n", half, ranks,
                  compositor.method().c_str(), static_cast<double>(worst));
      failed |= worst > 1e-5f;
    }
    // Frame 2: the same compositor, each rank keeping its own piece.
    std::vector<int> rank_order(static_cast<std::size_t>(ranks));
    std::iota(rank_order.begin(), rank_order.end(), 0);
    frame = compositor.composite(std::span<const float>(mine), {}, {.keep_distributed = true});
    const float worst = check(frame, rank_order, half, background);
    std::printf("C++, half %d rank %d, kept distributed: region [%lld, %lld) x [%lld, %lld), largest difference %g\n",
                half, rank, static_cast<long long>(frame.region.x0), static_cast<long long>(frame.region.x1),
                static_cast<long long>(frame.region.y0), static_cast<long long>(frame.region.y1),
                static_cast<double>(worst));
    failed |= worst > 1e-5f;

    // A wrong-sized image is refused with a message naming the problem.
    try {
      compositor.composite(std::span<const float>(mine).first(8));
      failed = 1;
    } catch (const sortlast::api::Error& e) {
      if (rank == 0) std::printf("C++, half %d: refused: %s\n", half, e.what());
    }
  } catch (const sortlast::api::Error& e) {
    std::fprintf(stderr, "rank %d: %s\n", world_rank, e.what());
    failed = 1;
  }
  MPI_Comm_free(&comm);
  int any_failed = 0;
  MPI_Allreduce(&failed, &any_failed, 1, MPI_INT, MPI_MAX, world);
  return any_failed;
}

}  // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  const int rc = run(MPI_COMM_WORLD);
  MPI_Finalize();
  return rc;
}
