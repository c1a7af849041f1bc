// What the agreement check costs a frame: mpirun -n P api_agreement_cost [frames] [side]. Times
// `frames` calls each of: the check alone (a frame's seven fields); the internal compositor's
// composite of a side x side rgba32 image (no check); the public API's composite of the same
// image (the check, then the same composite); interleaved, so that a busy machine slows all three
// alike. Prints, in microseconds, the 10th, 50th and 90th percentile of each call's time (the
// largest over ranks of each rank's percentile) and the public API's median t_frame.
#include <mpi.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "sortlast/comm/agreement.hpp"
#include "sortlast/comm/mpi_comm.hpp"
#include "sortlast/composite/compositor.hpp"
#include "sortlast/sortlast.hpp"

namespace {

// The `q` quantile of `times` in microseconds, the largest over ranks.
double quantile(std::vector<double> times, double q) {
  std::sort(times.begin(), times.end());
  double mine = times[static_cast<std::size_t>(q * static_cast<double>(times.size() - 1))] * 1e6, slowest = 0;
  MPI_Allreduce(&mine, &slowest, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
  return slowest;
}

template <class F>
void timed(std::vector<double>& into, F&& f) {
  const double t0 = MPI_Wtime();
  f();
  into.push_back(MPI_Wtime() - t0);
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
    std::vector<double> check, bare, checked, t_frame;
    for (int i = 0; i < frames + 10; ++i) {
      if (i == 10) check.clear(), bare.clear(), checked.clear(), t_frame.clear();  // the first ten warm up
      timed(check, [&] { (void)sortlast::disagreement(*comm, fields, {}); });
      timed(bare, [&] { internal.composite(typed); });
      timed(checked, [&] { api.composite(std::span<const float>(pixels)); });
      t_frame.push_back(api.stats().t_frame);
    }
    const auto row = [&](const char* name, const std::vector<double>& t) {
      const double p10 = quantile(t, 0.1), p50 = quantile(t, 0.5), p90 = quantile(t, 0.9);
      if (rank == 0) std::printf("  %-28s %9.2f %9.2f %9.2f\n", name, p10, p50, p90);
    };
    if (rank == 0)
      std::printf("%d ranks, %d calls each of a %lldx%lld rgba32 frame; microseconds, slowest rank:\n"
                  "  %-28s %9s %9s %9s\n", ranks, frames, static_cast<long long>(side), static_cast<long long>(side),
                  "", "p10", "median", "p90");
    row("check alone", check);
    row("composite without the check", bare);
    row("composite with the check", checked);
    std::sort(t_frame.begin(), t_frame.end());
    if (rank == 0) std::printf("  median t_frame of the API (root): %.2f\n", t_frame[t_frame.size() / 2] * 1e6);
  }
  MPI_Finalize();
  return 0;
}
