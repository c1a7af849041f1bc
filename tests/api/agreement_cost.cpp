// What the agreement check costs a frame: mpirun -n P api_agreement_cost [frames] [side]. Times,
// per call and as the slowest rank saw them, `frames` calls of: the check alone (a frame's seven
// fields); the internal compositor's composite of a side x side rgba32 image (no check); the
// public API's composite of the same image (the check, then the same composite); and prints the
// public API's mean t_frame. Five rounds, alternating, so that a busy moment shows as spread.
#include <mpi.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "sortlast/comm/agreement.hpp"
#include "sortlast/comm/mpi_comm.hpp"
#include "sortlast/composite/compositor.hpp"
#include "sortlast/sortlast.hpp"

namespace {

// Seconds per call of `f` over `n` calls, the largest over ranks.
template <class F>
double per_call(int n, F&& f) {
  MPI_Barrier(MPI_COMM_WORLD);
  const double t0 = MPI_Wtime();
  for (int i = 0; i < n; ++i) f();
  double t = (MPI_Wtime() - t0) / n, slowest = 0;
  MPI_Allreduce(&t, &slowest, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
  return slowest;
}

}  // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  const int frames = argc > 1 ? std::atoi(argv[1]) : 1000;
  const std::int64_t side = argc > 2 ? std::atoll(argv[2]) : 8;
  int rank = 0, ranks = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  {
    std::unique_ptr<sortlast::Communicator> comm = sortlast::make_communicator(MPI_COMM_WORLD);
    std::vector<float> pixels(static_cast<std::size_t>(4 * side * side), 0.25f);
    sortlast::api::Compositor api(MPI_COMM_WORLD, side, side);
    sortlast::Compositor<sortlast::RGBA32> internal(*comm, side, side,
                                                    sortlast::CompositeOptions{sortlast::parse_method("bsbrc")});
    const std::span<const sortlast::RGBA32> typed(reinterpret_cast<const sortlast::RGBA32*>(pixels.data()),
                                                  static_cast<std::size_t>(side * side));
    const std::array<sortlast::AgreedField, 7> fields{{{"a", side}, {"b", side}, {"c", 0}, {"d", 1, nullptr, true},
                                                       {"e", 0}, {"f", 0}, {"g", 2, nullptr, true}}};
    if (rank == 0)
      std::printf("%d ranks, %d calls of a %lldx%lld rgba32 image, microseconds per call (slowest rank):\n", ranks,
                  frames, static_cast<long long>(side), static_cast<long long>(side));
    for (int round = 0; round < 5; ++round) {
      const double check = per_call(frames, [&] { (void)sortlast::disagreement(*comm, fields, {}); });
      const double bare = per_call(frames, [&] { internal.composite(typed); });
      double t_frame = 0;
      const double checked = per_call(frames, [&] {
        api.composite(std::span<const float>(pixels));
        t_frame += api.stats().t_frame;
      });
      if (rank == 0)
        std::printf("  check alone %.2f, composite without the check %.2f, with it %.2f (t_frame %.2f)\n",
                    check * 1e6, bare * 1e6, checked * 1e6, t_frame / frames * 1e6);
    }
  }
  MPI_Finalize();
  return 0;
}
