// limits: this machine's memory and MPI bandwidths, measured in the same run as a benchmark, for the
// compositing lower bound of bench/compositing_bound.py (docs/performance.md, "How far from the limit").
//
//   mpirun -n 2 limits [--bytes N] [--message-bytes N] [--repeat R] [--json FILE]
//
// Rank 0 alone (the others wait in a barrier) times, on buffers of N bytes (default 256 MiB, far
// beyond any cache):
//   memcpy   memcpy of one buffer into another; GB/s counts the bytes copied (each read once and
//            written once);
//   read     a streaming OR of every 64-bit word of one buffer: the read bandwidth of one core.
// Ranks 0 and 1 then time messages of N bytes (default 64 MiB):
//   mpi_exchange  MPI_Sendrecv, both ranks sending and receiving at once; GB/s is per direction
//                 (the bytes one rank receives over the time of the exchange);
//   mpi_one_way   rank 0 sends, rank 1 receives; the time of the slower of the two.
// Every figure is timed R times (default 9), after one untimed run that touches every page; the
// median and the best are printed and written. With one rank the MPI figures are left out.
#include <mpi.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <exception>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace {

// The median and the best of repeated timings of one transfer of `bytes` bytes.
struct Bandwidth {
  double median_gbps = 0;
  double best_gbps = 0;
  std::vector<double> seconds;
};

// Turns R timings of moving `bytes` bytes into GB/s (1e9 bytes a second), median and best.
Bandwidth summarize(std::vector<double> seconds, std::size_t bytes) {
  Bandwidth b;
  b.seconds = seconds;
  std::sort(seconds.begin(), seconds.end());
  const std::size_t n = seconds.size();
  const double median = n % 2 == 1 ? seconds[n / 2] : 0.5 * (seconds[n / 2 - 1] + seconds[n / 2]);
  b.median_gbps = static_cast<double>(bytes) / median / 1e9;
  b.best_gbps = static_cast<double>(bytes) / seconds.front() / 1e9;
  return b;
}

// Runs `once` one untimed time and then `repeat` timed times; returns the seconds of each timed run.
std::vector<double> time_repeats(int repeat, const std::function<void()>& once) {
  once();
  std::vector<double> seconds;
  for (int i = 0; i < repeat; ++i) {
    const double start = MPI_Wtime();
    once();
    seconds.push_back(MPI_Wtime() - start);
  }
  return seconds;
}

// ORs every 64-bit word of `words`, eight independent accumulators wide so that the compiler
// vectorizes it and the loop is bound by memory, not by one chain of ORs.
std::uint64_t or_all_words(const std::vector<std::uint64_t>& words) {
  std::uint64_t acc[8] = {};
  const std::size_t n = words.size() / 8 * 8;
  for (std::size_t i = 0; i < n; i += 8) {
    for (std::size_t k = 0; k < 8; ++k) {
      acc[k] |= words[i + k];
    }
  }
  std::uint64_t all = 0;
  for (std::size_t i = n; i < words.size(); ++i) {
    all |= words[i];
  }
  for (const std::uint64_t a : acc) {
    all |= a;
  }
  return all;
}

nlohmann::json to_json(const Bandwidth& b) {
  return {{"median_gbps", b.median_gbps}, {"best_gbps", b.best_gbps}, {"seconds", b.seconds}};
}

int run(int argc, char** argv) {
  int rank = 0;
  int ranks = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);

  CLI::App app{"Measures memcpy, memory read and MPI bandwidths (run under mpirun -n 2)"};
  std::size_t memory_bytes = std::size_t{256} << 20;
  std::size_t message_bytes = std::size_t{64} << 20;
  int repeat = 9;
  std::string json_path;
  app.add_option("--bytes", memory_bytes, "bytes per memory buffer (default 256 MiB)")
      ->check(CLI::Range(std::size_t{64}, std::size_t{1} << 40));
  app.add_option("--message-bytes", message_bytes, "bytes per MPI message (default 64 MiB)")
      ->check(CLI::Range(std::size_t{1}, (std::size_t{1} << 31) - 1));
  app.add_option("--repeat", repeat, "timed runs per figure (default 9)")->check(CLI::Range(1, 1000));
  app.add_option("--json", json_path, "write the figures to this JSON file (rank 0)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = rank == 0 ? app.exit(e) : (e.get_exit_code() == 0 ? 0 : 1);
    return code;
  }

  nlohmann::json out = {{"program", "bench/limits"},
                        {"ranks", ranks},
                        {"hardware_threads", std::thread::hardware_concurrency()},
                        {"memory_bytes", memory_bytes},
                        {"message_bytes", message_bytes},
                        {"repeat", repeat}};

  // Memory, on rank 0 alone.
  if (rank == 0) {
    const std::size_t words = memory_bytes / sizeof(std::uint64_t);
    std::vector<std::uint64_t> source(words);
    std::vector<std::uint64_t> target(words);
    for (std::size_t i = 0; i < words; ++i) {
      source[i] = i * 0x9E3779B97F4A7C15ULL;
    }
    const std::size_t bytes = words * sizeof(std::uint64_t);
    const Bandwidth copy = summarize(
        time_repeats(repeat, [&] { std::memcpy(target.data(), source.data(), bytes); }), bytes);
    volatile std::uint64_t sink = 0;
    const Bandwidth read = summarize(time_repeats(repeat, [&] { sink = sink | or_all_words(target); }), bytes);
    out["memcpy"] = to_json(copy);
    out["read"] = to_json(read);
    std::printf("memcpy        %7.2f GB/s median, %7.2f best (%zu MiB, %d runs)\n", copy.median_gbps,
                copy.best_gbps, bytes >> 20, repeat);
    std::printf("memory read   %7.2f GB/s median, %7.2f best\n", read.median_gbps, read.best_gbps);
  }
  MPI_Barrier(MPI_COMM_WORLD);

  // MPI, between ranks 0 and 1; the others only take part in the barriers.
  if (ranks >= 2) {
    const bool pair = rank < 2;
    const int peer = 1 - rank;
    const int count = static_cast<int>(message_bytes);
    std::vector<char> send(pair ? message_bytes : 0, static_cast<char>(rank + 1));
    std::vector<char> receive(pair ? message_bytes : 0, 0);
    // The seconds of R timed runs of `transfer` after one untimed one (which touches the pages and
    // sets up the connection); each is the slower rank's, from a barrier that starts them together.
    auto transfer_seconds = [&](const std::function<void()>& transfer) {
      std::vector<double> seconds;
      for (int i = 0; i <= repeat; ++i) {
        MPI_Barrier(MPI_COMM_WORLD);
        const double start = MPI_Wtime();
        if (pair) {
          transfer();
        }
        double mine = MPI_Wtime() - start;
        double slowest = 0;
        MPI_Allreduce(&mine, &slowest, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
        if (i > 0) {
          seconds.push_back(slowest);
        }
      }
      return seconds;
    };
    const Bandwidth exchange = summarize(transfer_seconds([&] {
                                           MPI_Sendrecv(send.data(), count, MPI_BYTE, peer, 0, receive.data(), count,
                                                        MPI_BYTE, peer, 0, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
                                         }),
                                         message_bytes);
    const Bandwidth one_way = summarize(transfer_seconds([&] {
                                          if (rank == 0) {
                                            MPI_Send(send.data(), count, MPI_BYTE, 1, 1, MPI_COMM_WORLD);
                                          } else {
                                            MPI_Recv(receive.data(), count, MPI_BYTE, 0, 1, MPI_COMM_WORLD,
                                                     MPI_STATUS_IGNORE);
                                          }
                                        }),
                                        message_bytes);
    if (rank == 1 && receive[0] != 1) {
      throw std::runtime_error("limits: rank 1 did not receive rank 0's bytes");
    }
    if (rank == 0) {
      out["mpi_exchange"] = to_json(exchange);
      out["mpi_one_way"] = to_json(one_way);
      std::printf("MPI exchange  %7.2f GB/s per direction median, %7.2f best (%zu MiB messages)\n",
                  exchange.median_gbps, exchange.best_gbps, message_bytes >> 20);
      std::printf("MPI one way   %7.2f GB/s median, %7.2f best\n", one_way.median_gbps, one_way.best_gbps);
    }
  } else if (rank == 0) {
    std::printf("MPI           not measured: run with mpirun -n 2\n");
  }

  if (rank == 0 && !json_path.empty()) {
    std::ofstream file(json_path);
    file << out.dump(1) << "\n";
    if (!file) {
      throw std::runtime_error(json_path + ": cannot write the JSON file");
    }
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int code = 0;
  try {
    code = run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    MPI_Abort(MPI_COMM_WORLD, 1);
  }
  MPI_Finalize();
  return code;
}
