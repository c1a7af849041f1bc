// The C++ API's options at P ranks: each changes what it should and nothing else. radix, remainder
// and wire give the default method's image (exactly, or within the wire's rounding), with the
// stage count or bytes the option implies; pieces kept distributed, put together, are the gathered
// image; bad values throw the same Error naming the option on every rank. Exits non-zero on every
// rank if any rank saw a case go wrong.
#include <mpi.h>

#include <cmath>
#include <cstdio>
#include <algorithm>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <sortlast/sortlast.hpp>

namespace {

namespace sl = sortlast::api;

constexpr std::int64_t kWidth = 37, kHeight = 23;
int rank = 0, ranks = 0, failures = 0;

void fail(const std::string& what) {
  std::fprintf(stderr, "rank %d: FAILED %s\n", rank, what.c_str());
  ++failures;
}

// This rank's premultiplied RGBA image: a half-transparent rectangle that shifts with the rank.
std::vector<float> image() {
  std::vector<float> pixels(static_cast<std::size_t>(4 * kWidth * kHeight), 0.0f);
  for (std::int64_t y = rank * 2; y < kHeight - 3; ++y)
    for (std::int64_t x = rank * 3; x < kWidth - rank; ++x) {
      float* p = &pixels[static_cast<std::size_t>(4 * (y * kWidth + x))];
      const float a = 0.3f + 0.1f * static_cast<float>(rank % 5);
      p[0] = a * static_cast<float>(x) / kWidth;
      p[1] = a * static_cast<float>(y) / kHeight;
      p[2] = a * 0.5f;
      p[3] = a;
    }
  return pixels;
}

// The largest channel difference between two images.
double difference(std::span<const float> a, std::span<const float> b) {
  if (a.size() != b.size()) return 1e9;
  double most = 0;
  for (std::size_t i = 0; i < a.size(); ++i) most = std::max(most, std::abs(double(a[i]) - double(b[i])));
  return most;
}

struct Composited {
  std::vector<float> pixels;  // on rank 0
  sl::Stats stats;
};

// One gathered frame of this rank's image with `options`, in reverse rank order.
Composited composite(const sl::Options& options) {
  sl::Compositor c(MPI_COMM_WORLD, kWidth, kHeight, sl::PixelFormat::rgba32, options);
  std::vector<int> order;
  for (int r = ranks - 1; r >= 0; --r) order.push_back(r);
  const std::vector<float> mine = image();
  const sl::Frame f = c.composite(std::span<const float>(mine), order);
  const std::span<const float> out = f.pixels_as<float>();
  return {{out.begin(), out.end()}, c.stats()};
}

int largest(int value) {
  int most = 0;
  MPI_Allreduce(&value, &most, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
  return most;
}

// `options` must give the reference image within `tolerance`, with at most `stages` stages on every rank
// (0: not checked); returns the root's bytes sent.
std::int64_t same_image(const std::string& what, const sl::Options& options, const std::vector<float>& reference,
                        double tolerance, int stages = 0) {
  try {
    const Composited got = composite(options);
    if (rank == 0 && difference(got.pixels, reference) > tolerance)
      fail(what + ": differs from the default by " + std::to_string(difference(got.pixels, reference)));
    if (stages > 0 && largest(got.stats.stages) != stages)
      fail(what + ": " + std::to_string(largest(got.stats.stages)) + " stages, not " + std::to_string(stages));
    if (rank == 0 && !(got.stats.t_frame > 0)) fail(what + ": t_frame is not positive on the root");
    if (rank == 0) std::printf("%-28s stages %d  bytes sent %lld\n", what.c_str(), largest(got.stats.stages),
                               static_cast<long long>(got.stats.bytes_sent));
    else largest(got.stats.stages);
    return got.stats.bytes_sent;
  } catch (const std::exception& e) {
    fail(what + ": " + e.what());
    return 0;
  }
}

void options_change_what_they_should() {
  const Composited reference = composite({});
  // radixk in one round of P, and (for even P > 2) in rounds of 2 and P / 2.
  same_image("radix {P}", {.method = "radixk-brc", .radix = {ranks}}, reference.pixels, 1e-6, 1);
  if (ranks % 2 == 0 && ranks > 2)
    same_image("radix {2, P/2}", {.method = "radixk", .radix = {2, ranks / 2}}, reference.pixels, 1e-6, 2);
  // The remainder: the same image; another schedule (other bytes sent) only when P is no power of two.
  for (const char* method : {"bs", "bsbrc", "bsi-rle"}) {
    std::int64_t bytes[2] = {};
    for (int fold = 0; fold < 2; ++fold)
      bytes[fold] = same_image(std::string(method) + (fold ? " remainder fold" : " remainder telescope"),
                               {.method = method, .remainder = fold ? "fold" : "telescope"}, reference.pixels, 1e-6);
    const bool power_of_two = (ranks & (ranks - 1)) == 0;
    if (rank == 0 && std::string(method) != "bs" && (bytes[0] == bytes[1]) != power_of_two)
      fail(std::string(method) + ": fold and telescope send " + std::to_string(bytes[1]) + " and " +
           std::to_string(bytes[0]) + " bytes at P = " + std::to_string(ranks));
  }
  // The wire: the same image within its rounding, in fewer bytes.
  const std::int64_t native = same_image("bs wire native", {.method = "bs", .wire = "native"}, reference.pixels, 1e-6);
  const std::int64_t half = same_image("bs wire half", {.method = "bs", .wire = "half"}, reference.pixels, 4e-3 * ranks);
  const std::int64_t narrow =
      same_image("bs wire rgba8", {.method = "bs", .wire = "rgba8"}, reference.pixels, 4.0 / 255 * ranks);
  if (rank == 0 && !(narrow < half && half < native))
    fail("the wire formats send fewer bytes: native " + std::to_string(native) + ", half " + std::to_string(half) +
         ", rgba8 " + std::to_string(narrow));
}

// Every rank's piece, kept distributed, sent to rank 0 and put together there, must be the
// gathered image of the same method exactly, each pixel in exactly one piece.
void pieces_make_the_image(const std::string& method) {
  try {
    const Composited gathered = composite({.method = method});
    sl::Compositor c(MPI_COMM_WORLD, kWidth, kHeight, sl::PixelFormat::rgba32, {.method = method});
    std::vector<int> order;
    for (int r = ranks - 1; r >= 0; --r) order.push_back(r);
    const std::vector<float> mine = image();
    const sl::Frame f = c.composite(std::span<const float>(mine), order, {.keep_distributed = true});
    const sl::Region& g = f.region;
    std::vector<float> piece(static_cast<std::size_t>(4 * kWidth * kHeight), 0.0f);  // owned pixels, others 0
    std::vector<int> owned(static_cast<std::size_t>(kWidth * kHeight), 0);
    for (std::int64_t y = g.y0; y < g.y1; ++y)
      for (std::int64_t x = g.x0; x < g.x1; ++x) {
        const std::int64_t i = y * kWidth + x;
        if (((g.rows ? y : i) - g.phase) % g.stride != 0) continue;
        owned[static_cast<std::size_t>(i)] = 1;
        for (int k = 0; k < 4; ++k)
          piece[static_cast<std::size_t>(4 * i + k)] = f.pixels_as<float>()[static_cast<std::size_t>(4 * i + k)];
      }
    std::vector<float> whole(piece.size());
    std::vector<int> cover(owned.size());
    MPI_Reduce(piece.data(), whole.data(), static_cast<int>(piece.size()), MPI_FLOAT, MPI_SUM, 0, MPI_COMM_WORLD);
    MPI_Reduce(owned.data(), cover.data(), static_cast<int>(owned.size()), MPI_INT, MPI_SUM, 0, MPI_COMM_WORLD);
    if (rank != 0) return;
    for (int n : cover)
      if (n != 1) return fail(method + " kept distributed: a pixel is in " + std::to_string(n) + " pieces");
    if (difference(whole, gathered.pixels) != 0)
      fail(method + " kept distributed: the pieces differ from the gathered image by " +
           std::to_string(difference(whole, gathered.pixels)));
    if (!(c.stats().t_frame > 0)) fail(method + " kept distributed: t_frame is not positive on rank 0");
  } catch (const std::exception& e) {
    fail(method + " kept distributed: " + e.what());
  }
}

// `options` must throw Error on every rank with `want` in its message, the same text everywhere.
void refused(const std::string& what, const sl::Options& options, const std::string& want,
             sl::PixelFormat format = sl::PixelFormat::rgba32) {
  std::string got = "<no error>";
  try {
    sl::Compositor c(MPI_COMM_WORLD, kWidth, kHeight, format, options);
  } catch (const sl::Error& e) {
    got = e.what();
  }
  if (rank == 0) std::printf("%s: %s\n", what.c_str(), got.c_str());
  if (got.find(want) == std::string::npos) fail(what + ": expected \"" + want + "\", got \"" + got + "\"");
  unsigned long long h = std::hash<std::string>{}(got), low = 0, high = 0;
  MPI_Allreduce(&h, &low, 1, MPI_UNSIGNED_LONG_LONG, MPI_MIN, MPI_COMM_WORLD);
  MPI_Allreduce(&h, &high, 1, MPI_UNSIGNED_LONG_LONG, MPI_MAX, MPI_COMM_WORLD);
  if (low != high) fail(what + ": the ranks' messages differ");
}

// rgba8 with rounding "down": each over rounds its product down, so the image is the one of a
// reference that blends front to back with floor((255 - a) * back / 255), exactly, while
// "nearest" gives the rounded reference exactly; the ranks' images are opaque enough that the
// two differ. The statistics split rank_t_comp into encoding and compositing.
void rgba8_rounding() {
  auto pixels_of = [](int r) {
    std::vector<std::uint8_t> p(static_cast<std::size_t>(4 * kWidth * kHeight), 0);
    for (std::int64_t i = 0; i < kWidth * kHeight; ++i) {
      const auto a = static_cast<std::uint8_t>(40 + 37 * ((i + 3 * r) % 6));
      for (int k = 0; k < 3; ++k) p[static_cast<std::size_t>(4 * i + k)] = static_cast<std::uint8_t>((a * (k + 1 + r)) % (a + 1));
      p[static_cast<std::size_t>(4 * i + 3)] = a;
    }
    return p;
  };
  for (const char* rounding : {"nearest", "down"}) {
    try {
      sl::Compositor c(MPI_COMM_WORLD, kWidth, kHeight, sl::PixelFormat::rgba8, {.method = "bs", .rounding = rounding});
      const std::vector<std::uint8_t> mine = pixels_of(rank);
      const sl::Frame f = c.composite(std::span<const std::uint8_t>(mine));
      const sl::Stats& st = c.stats();
      if (std::abs(st.rank_t_encode + st.rank_t_composite - st.rank_t_comp) > 1e-9 || st.rank_t_frame <= 0 ||
          st.rank_t_gather < 0)
        fail(std::string("rounding ") + rounding + ": rank_t_encode + rank_t_composite != rank_t_comp, or no rank_t_frame");
      if (rank != 0) continue;
      const bool down = std::string(rounding) == "down";
      // Binary swap's association: pairs, then pairs of pairs; a remainder of one rank (P = 3, 5)
      // telescopes in behind. The reference blends in the same association, so only the rounding
      // can differ. Other remainders associate otherwise and are not checked here.
      int power = 1;
      while (power * 2 <= ranks) power *= 2;
      if (ranks - power > 1) continue;
      auto over8 = [&](const std::vector<int>& front, const std::vector<int>& back) {
        std::vector<int> out(front.size());
        for (std::size_t i = 0; i < front.size(); i += 4)
          for (std::size_t k = 0; k < 4; ++k) {
            const int t = (255 - front[i + 3]) * back[i + k];
            out[i + k] = std::min(255, front[i + k] + (down ? t / 255 : (t + 127) / 255));
          }
        return out;
      };
      std::vector<std::vector<int>> level;
      for (int r = 0; r < power; ++r) {
        const auto p = pixels_of(r);
        level.emplace_back(p.begin(), p.end());
      }
      while (level.size() > 1) {
        std::vector<std::vector<int>> next;
        for (std::size_t i = 0; i < level.size(); i += 2) next.push_back(over8(level[i], level[i + 1]));
        level = next;
      }
      std::vector<int> want = level[0];
      if (ranks > power) {
        const auto p = pixels_of(power);
        want = over8(want, std::vector<int>(p.begin(), p.end()));
      }
      const std::span<const std::uint8_t> got = f.pixels_as<std::uint8_t>();
      for (std::size_t i = 0; i < got.size(); ++i)
        if (got[i] != want[i]) {
          fail(std::string("rounding ") + rounding + ": channel " + std::to_string(i) + " is " + std::to_string(got[i]) +
               ", the reference " + std::to_string(want[i]));
          break;
        }
    } catch (const std::exception& e) {
      fail(std::string("rounding ") + rounding + ": " + e.what());
    }
  }
}

void bad_values_refused() {
  const int last = ranks - 1;
  refused("an unknown remainder", {.remainder = "zigzag"}, "unknown remainder strategy 'zigzag' (expected telescope or fold)");
  refused("an unknown wire format", {.wire = "float8"}, "unknown wire format 'float8'");
  refused("a radix whose product is not P", {.method = "radixk", .radix = {ranks + 1}},
          "radix " + std::to_string(ranks + 1) + " multiplies to " + std::to_string(ranks + 1));
  refused("a radix of 0", {.method = "radixk", .radix = {0, ranks}}, "radix 0 is not a positive number");
  refused("a radix with bsbrc", {.method = "bsbrc", .radix = {ranks}},
          "a radix is for the radixk methods, not for method 'bsbrc'");
  refused("a half wire for depth pixels", {.wire = "half"}, "wire format 'half' would round the depth",
          sl::PixelFormat::rgbaz32);
  refused("different radixes", {.method = "radixk", .radix = {rank == last ? 1 : ranks, rank == last ? ranks : 1}},
          "ranks disagree on the method and options");
  refused("different wires", {.wire = rank == 0 ? "half" : "native"}, "ranks disagree on the method and options");
  refused("an unknown rounding", {.rounding = "sideways"}, "unknown rounding 'sideways' (expected nearest or down)",
          sl::PixelFormat::rgba8);
  refused("rounding down of float pixels", {.rounding = "down"}, "rounding \"down\" is for rgba8 pixels");
  refused("different roundings", {.rounding = rank == last ? "down" : "nearest"}, "ranks disagree on the method and options",
          sl::PixelFormat::rgba8);
  refused("different remainders", {.remainder = rank == last ? "fold" : "telescope"},
          "ranks disagree on the method and options");
}

}  // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  try {
    options_change_what_they_should();
    for (const char* method : {"bsbrc", "bs", "bslc", "bsi-rle", "bsi-brc", "radixk-rle", "direct", "serial"}) pieces_make_the_image(method);
    rgba8_rounding();
    bad_values_refused();
  } catch (const std::exception& e) {
    fail(std::string("the test itself: ") + e.what());
  }
  int any = 0;
  MPI_Allreduce(&failures, &any, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
  if (rank == 0) std::printf("C++ options on %d ranks: %s\n", ranks, any ? "FAILED" : "all as expected");
  MPI_Finalize();
  return any ? 1 : 0;
}
