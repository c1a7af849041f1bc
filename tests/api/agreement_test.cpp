// The C++ API when the ranks' calls do not agree, or one rank's input is bad: every case must throw
// sortlast::api::Error on every rank with the same message naming the field or the rank at fault
// (checked on every rank, and that all ranks got the same text), and nothing may hang (ctest's
// timeout). After a refused frame the compositor must composite correctly again. Exits non-zero
// on every rank if any rank saw a case go wrong. And the check allocates nothing: later frames of
// the public API allocate nothing (counted by replacing the global operator new).
#include <mpi.h>
#include <sys/resource.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <new>
#include <functional>
#include <string>
#include <vector>

#include <sortlast/sortlast.hpp>

#include "counting_new.hpp"

using sortlast::test::allocations;
using sortlast::test::counting;

namespace {

namespace sl = sortlast::api;

constexpr std::int64_t kWidth = 24, kHeight = 16;
int rank = 0, ranks = 0, failures = 0;

void fail(const std::string& what, const std::string& got) {
  std::fprintf(stderr, "rank %d: FAILED %s; got: \"%s\"\n", rank, what.c_str(), got.c_str());
  ++failures;
}

// "rank 3", "ranks 1 and 2", "ranks 1-4": the ranks from..to as the messages list them.
std::string rank_list(int from, int to) {
  if (from == to) return "rank " + std::to_string(from);
  if (to == from + 1) return "ranks " + std::to_string(from) + " and " + std::to_string(to);
  return "ranks " + std::to_string(from) + "-" + std::to_string(to);
}

// Whether every rank holds the same `text`.
bool same_everywhere(const std::string& text) {
  const unsigned long long h = std::hash<std::string>{}(text);
  unsigned long long low = 0, high = 0;
  MPI_Allreduce(&h, &low, 1, MPI_UNSIGNED_LONG_LONG, MPI_MIN, MPI_COMM_WORLD);
  MPI_Allreduce(&h, &high, 1, MPI_UNSIGNED_LONG_LONG, MPI_MAX, MPI_COMM_WORLD);
  return low == high;
}

// Runs `call`, which must throw Error on every rank, with the message `want` exactly (or, when
// `exact` is false, holding it), the same on every rank.
void refused(const std::string& what, const std::function<void()>& call, const std::string& want, bool exact = true) {
  std::string got;
  try {
    call();
    got = "<no error>";
  } catch (const sl::Error& e) {
    got = e.what();
  } catch (const std::exception& e) {
    got = std::string("<not an Error> ") + e.what();
  }
  if (rank == 0) std::printf("%s: %s\n", what.c_str(), got.c_str());
  if (exact ? got != want : got.find(want) == std::string::npos) fail(what + ": expected \"" + want + "\"", got);
  if (!same_everywhere(got)) fail(what + ": the ranks' messages differ", got);
}

std::vector<float> image() {
  std::vector<float> pixels(static_cast<std::size_t>(4 * kWidth * kHeight));
  for (std::size_t i = 0; i < pixels.size(); i += 4) {
    pixels[i] = 0.5f * static_cast<float>(rank % 2);
    pixels[i + 1] = 0.25f;
    pixels[i + 3] = 0.5f;
  }
  return pixels;
}

// A frame every rank calls alike: it must succeed, with the opacity of P layers of 0.5 on rank 0.
void good_frame(sl::Compositor& c, const std::vector<float>& mine, const std::string& after) {
  try {
    const sl::Frame f = c.composite(std::span<const float>(mine));
    const float want = 1.0f - std::pow(0.5f, static_cast<float>(ranks));
    if (rank == 0 && std::abs(f.pixels_as<float>()[3] - want) > 1e-6f) fail("a good frame after " + after, "a wrong opacity");
  } catch (const std::exception& e) {
    fail("a good frame after " + after, e.what());
  }
}

void frames() {
  const int last = ranks - 1;
  const std::string others = rank_list(1, last), differ = ranks == 2 ? " differs" : " differ";
  counting = true;
  sl::Compositor c(MPI_COMM_WORLD, kWidth, kHeight);
  counting = false;
  if (allocations.load() == 0) fail("the count sees the compositor's own buffers", "0 allocations");
  const std::vector<float> mine = image();
  const void* pixels = mine.data();
  good_frame(c, mine, "nothing");
  good_frame(c, mine, "one frame");
  allocations = 0;
  counting = true;
  for (int k = 0; k < 3; ++k) c.composite(std::span<const float>(mine));
  counting = false;
  if (allocations.load() != 0) fail("later frames allocate nothing", std::to_string(allocations.load()) + " allocations");

  refused("null pixels on one rank", [&] { c.composite(rank == last ? nullptr : pixels); },
          "rank " + std::to_string(last) + ": the pixels to composite are a null pointer");
  good_frame(c, mine, "null pixels");

  std::vector<int> bad(static_cast<std::size_t>(ranks));
  for (int k = 0; k < ranks; ++k) bad[static_cast<std::size_t>(k)] = k;
  bad[1] = 0;
  refused("a bad order on one rank", [&] { c.composite(pixels, rank == last ? std::span<const int>(bad) : std::span<const int>()); },
          "rank " + std::to_string(last) + ": visibility order is not a permutation of the ranks (at entry 1: 0); " +
              "ranks disagree on the visibility order: rank " + std::to_string(last) + " differs from " +
              rank_list(0, last - 1));
  good_frame(c, mine, "a bad order");

  const std::vector<int> short_order{0};
  refused("an order of the wrong length on rank 0", [&] { c.composite(pixels, rank == 0 ? std::span<const int>(short_order) : std::span<const int>()); },
          "rank 0: visibility order lists 1 ranks but there are " + std::to_string(ranks), false);
  good_frame(c, mine, "a short order");

  refused("different roots", [&] { c.composite(pixels, {}, {.root = rank == 0 ? 0 : 1}); },
          "ranks disagree on the root: 0 on rank 0, 1 on " + others);
  good_frame(c, mine, "different roots");

  std::vector<int> back(static_cast<std::size_t>(ranks));
  for (int k = 0; k < ranks; ++k) back[static_cast<std::size_t>(k)] = ranks - 1 - k;
  refused("different orders", [&] { c.composite(pixels, rank == 0 ? std::span<const int>(back) : std::span<const int>()); },
          "ranks disagree on the visibility order: " + others + differ + " from rank 0");
  good_frame(c, mine, "different orders");

  refused("gathered on some ranks, kept distributed on others",
          [&] { c.composite(pixels, {}, {.root = 0, .keep_distributed = rank != 0}); },
          "ranks disagree on where the result goes: gathered on rank 0, kept distributed on " + others);
  good_frame(c, mine, "different targets");

  refused("a root that is not a rank", [&] { c.composite(pixels, {}, {.root = -1}); }, "root -1 is not a rank of " + std::to_string(ranks));
  good_frame(c, mine, "a bad root");

  const std::vector<float> wrong_size(mine.begin(), mine.end() - 4);
  refused("too few values on one rank",
          [&] { c.composite(std::span<const float>(rank == last ? wrong_size : mine)); },
          "rank " + std::to_string(last) + ": the image has " + std::to_string(wrong_size.size()) +
              " values but a 24x16 rgba32 image has " + std::to_string(mine.size()));
  good_frame(c, mine, "a wrong size");

  const std::vector<double> doubles(mine.size());
  refused("doubles on rank 0", [&] {
        if (rank == 0) c.composite(std::span<const double>(doubles));
        else c.composite(std::span<const float>(mine));
      },
      "rank 0: pixels of double given to a compositor of rgba32 pixels");
  good_frame(c, mine, "doubles");

  refused("refuse() on rank 1", [&] {
        if (rank == 1) c.refuse("the renderer ran out of bricks");
        else c.composite(pixels);
      },
      "rank 1: the renderer ran out of bricks");
  good_frame(c, mine, "refuse()");

  refused("refuse() everywhere, for different reasons", [&] { c.refuse("reason " + std::to_string(rank)); },
          "the input of " + rank_list(0, last) + " is refused; rank 0: reason 0");
  good_frame(c, mine, "refuse() everywhere");
}

void creation() {
  const int last = ranks - 1;
  const std::string others = rank_list(1, last), differ = ranks == 2 ? " differs" : " differ";
  const auto make = [](std::int64_t w, std::int64_t h, sl::PixelFormat f = sl::PixelFormat::rgba32, sl::Options o = {}) {
    sl::Compositor c(MPI_COMM_WORLD, w, h, f, o);
  };
  refused("different widths", [&] { make(rank == 0 ? 24 : 25, kHeight); },
          "ranks disagree on the image width: 24 on rank 0, 25 on " + others);
  refused("different heights and formats", [&] {
        make(kWidth, rank == last ? 17 : kHeight, rank == last ? sl::PixelFormat::ga64 : sl::PixelFormat::rgba32);
      },
      "ranks disagree on the image height: 16 on " + rank_list(0, last - 1) + ", 17 on rank " + std::to_string(last) +
          "; ranks disagree on the pixel format: rgba32 on " + rank_list(0, last - 1) + ", ga64 on rank " +
          std::to_string(last));
  if (ranks >= 4)
    refused("a different height on rank 3 alone", [&] { make(kWidth, rank == 3 ? 17 : kHeight); },
            std::string("ranks disagree on the image height: 16 on ") + (ranks == 4 ? "ranks 0-2" : "ranks 0-2 and 4") +
                ", 17 on rank 3");
  refused("different methods", [&] { make(kWidth, kHeight, sl::PixelFormat::rgba32, {.method = rank == 0 ? "bs" : "bsbrc"}); },
          "ranks disagree on the method and options: " + others + differ + " from rank 0");
  refused("different backgrounds", [&] {
        make(kWidth, kHeight, sl::PixelFormat::rgba32, {.method = "bsbrc", .background = {0, 0, 0, rank == 0 ? 1.0 : 0.5}});
      },
      "ranks disagree on the method and options: " + others + differ + " from rank 0");
  refused("an unknown method on the last rank",
          [&] { make(kWidth, kHeight, sl::PixelFormat::rgba32, {.method = rank == last ? "no-such" : "bsbrc"}); },
          "rank " + std::to_string(last) + ": unknown method 'no-such'", false);
  refused("an overflowing size", [&] { make(std::int64_t{1} << 40, std::int64_t{1} << 40); },
          "image of 1099511627776 x 1099511627776 rgba32 pixels needs 1.8e+16 GiB, more than 64-bit sizes can address");
  refused("a size beyond this machine's memory", [&] { make(std::int64_t{1} << 31, std::int64_t{1} << 20); },
          "image of 2147483648 x 1048576 rgba32 pixels needs 3.36e+07 GiB, more than the ", false);
  refused("a negative size on rank 0", [&] { make(rank == 0 ? -1 : kWidth, kHeight); },
          "rank 0: image size -1x16 is negative; ranks disagree on the image width: -1 on rank 0, 24 on " + others);
  refused("refuse_creation() on rank 1", [&] {
        if (rank == 1) sl::Compositor::refuse_creation(MPI_COMM_WORLD, "no volume here");
        make(kWidth, kHeight);
      },
      "rank 1: no volume here");

  // Out of memory on the last rank alone: its address space capped just above what it uses, a
  // 1 GiB image fails to allocate there, and every rank reports it.
  rlimit saved{};
  getrlimit(RLIMIT_AS, &saved);
  if (rank == last) {
    std::FILE* statm = std::fopen("/proc/self/statm", "r");
    unsigned long pages = 0;
    if (statm == nullptr || std::fscanf(statm, "%lu", &pages) != 1) fail("reading /proc/self/statm", "nothing");
    if (statm != nullptr) std::fclose(statm);
    rlimit capped = saved;
    capped.rlim_cur = static_cast<rlim_t>(pages) * 4096 + (rlim_t{256} << 20);
    setrlimit(RLIMIT_AS, &capped);
  }
  refused("no memory on the last rank", [&] { make(16384, 4096); },
          "rank " + std::to_string(last) +
              ": image of 16384 x 4096 rgba32 pixels needs 1 GiB and more for the compositor's buffers, which this rank "
              "could not allocate");
  if (rank == last) setrlimit(RLIMIT_AS, &saved);

  try {  // and after all that, a compositor made alike works
    sl::Compositor c(MPI_COMM_WORLD, kWidth, kHeight);
    good_frame(c, image(), "the refused creations");
  } catch (const std::exception& e) {
    fail("making a compositor after the refused ones", e.what());
  }
}

}  // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  try {
    frames();
    creation();
  } catch (const std::exception& e) {
    fail("the test itself", e.what());
  }
  int any = 0;
  MPI_Allreduce(&failures, &any, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
  if (rank == 0) std::printf("C++ agreement cases on %d ranks: %s\n", ranks, any ? "FAILED" : "all refused alike");
  MPI_Finalize();
  return any ? 1 : 0;
}
