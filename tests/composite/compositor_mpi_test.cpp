// The compositor that lives across frames: reused calls with different images and orders equal
// `serial`, the image kept distributed reassembles to it, the root may be any rank, and a call
// after the first ones allocates nothing (counted by replacing the global operator new).
#include <gtest/gtest.h>
#include <mpi.h>

#include <atomic>
#include <cstdio>
#include <cstring>
#include <cstdlib>
#include <new>
#include <numeric>

#include "sortlast/comm/mpi_communicator.hpp"
#include "sortlast/composite/compositor.hpp"
#include "sortlast/composite/simulator.hpp"
#include "test_images.hpp"

#include "counting_new.hpp"

namespace sortlast {
namespace {

using test::allocations;
using test::counting;

using sortlast::testing::max_difference;
using sortlast::testing::random_sparse_image;

constexpr std::int64_t kWidth = 57, kHeight = 43;

std::vector<int> shuffled(int p, unsigned seed) {
  std::vector<int> order(static_cast<std::size_t>(p));
  std::iota(order.begin(), order.end(), 0);
  std::mt19937 rng(seed);
  std::shuffle(order.begin(), order.end(), rng);
  return order;
}

// Frame `f` of rank `rank`: a different blob every frame; frame 2 is blank on every other rank.
Image<RGBA32> frame_image(int rank, int f) {
  if (f == 2 && rank % 2 == 1) return Image<RGBA32>(kWidth, kHeight);
  return random_sparse_image<RGBA32>(kWidth, kHeight, 1000u * static_cast<std::uint32_t>(f + 1) +
                                                          static_cast<std::uint32_t>(rank));
}

std::vector<CompositeOptions> methods() {
  std::vector<CompositeOptions> out;
  for (const std::string& name : all_method_names()) {
    const Method m = parse_method(name);
    if (m.serial) continue;
    out.push_back({m, {}, Remainder::telescope});
    if (m.schedule == ScheduleKind::halves) out.push_back({m, {}, Remainder::fold});
  }
  return out;
}

std::string describe(const CompositeOptions& o) {
  return method_name(o.method) + "/" + std::string(remainder_name(o.remainder));
}

Image<RGBA32> serial_of(Communicator& comm, int f, const std::vector<int>& order) {
  return composite(comm, frame_image(comm.rank(), f), {parse_method("serial"), order}).image;
}

// This rank's plan under method `name` in rank order.
Plan compositor_plan(Communicator& comm, const char* name) {
  return plan_for({parse_method(name), {}}, comm.size(), comm.rank(), kWidth, kHeight, PixelFormat::rgba32);
}

Image<RGBA32> as_image(std::span<const RGBA32> pixels) {
  Image<RGBA32> out(kWidth, kHeight);
  std::copy(pixels.begin(), pixels.end(), out.data());
  return out;
}

TEST(Compositor, ReusedWithDifferentImagesAndOrdersEqualsSerial) {
  auto comm = make_world_communicator();
  const int p = comm->size();
  const std::vector<int> first = shuffled(p, 7), second = shuffled(p, 8);
  std::vector<Image<RGBA32>> reference;
  for (int f = 0; f < 3; ++f) reference.push_back(serial_of(*comm, f, first));
  const Image<RGBA32> reordered = serial_of(*comm, 1, second);
  for (const CompositeOptions& base : methods()) {
    CompositeOptions options = base;
    options.order = first;
    Compositor<RGBA32> compositor(*comm, kWidth, kHeight, options);
    // Frames 0, 1, 2, then frame 1 again in another order, then frame 0 in the first order.
    const std::pair<int, const std::vector<int>*> calls[] = {{0, &first}, {1, &first}, {2, &first}, {1, &second},
                                                             {0, &first}};
    for (const auto& [f, order] : calls) {
      const Image<RGBA32> mine = frame_image(comm->rank(), f);
      const auto& frame = compositor.composite(std::span<const RGBA32>(mine.data(), mine.pixels().size()), *order);
      if (comm->rank() != 0) {
        EXPECT_TRUE(frame.image.empty());
        continue;
      }
      const Image<RGBA32>& expected = order == &second ? reordered : reference[static_cast<std::size_t>(f)];
      ASSERT_EQ(frame.image.size(), static_cast<std::size_t>(kWidth * kHeight));
      EXPECT_LE(max_difference(as_image(frame.image), expected), 1e-5) << describe(options) << " frame " << f;
      EXPECT_EQ(static_cast<int>(frame.all.size()), p);
      EXPECT_GE(frame.t_frame, frame.summary.t_gather);
    }
  }
}

// Every rank's piece placed into a blank image, summed over ranks (pieces are disjoint, so the
// sum is exact), equals serial; the pieces cover the image exactly once.
TEST(Compositor, KeptDistributedPiecesReassembleToSerial) {
  auto comm = make_world_communicator();
  const std::vector<int> order = shuffled(comm->size(), 9);
  const Image<RGBA32> expected = serial_of(*comm, 0, order);
  for (const CompositeOptions& base : methods()) {
    CompositeOptions options = base;
    options.order = order;
    Compositor<RGBA32> compositor(*comm, kWidth, kHeight, options);
    for (int f = 0; f < 2; ++f) {
      const Image<RGBA32> mine = frame_image(comm->rank(), 0);
      const auto& frame =
          compositor.composite(std::span<const RGBA32>(mine.data(), mine.pixels().size()), {}, FrameTarget{0, true});
      EXPECT_TRUE(frame.image.empty());
      Image<RGBA32> placed(kWidth, kHeight);
      for_each_span(frame.piece, frame.piece.rect, kWidth, [&](const Span& s) {
        for (std::int64_t i = 0; i < s.count; ++i)
          placed.data()[s.start + i * s.step] = frame.pixels[static_cast<std::size_t>(s.start + i * s.step)];
      });
      std::int64_t count = pixel_count(frame.piece, kWidth), total = 0;
      MPI_Allreduce(&count, &total, 1, MPI_INT64_T, MPI_SUM, MPI_COMM_WORLD);
      EXPECT_EQ(total, kWidth * kHeight) << describe(options);
      Image<RGBA32> sum(kWidth, kHeight);
      MPI_Reduce(placed.data(), sum.data(), static_cast<int>(kWidth * kHeight * 4), MPI_FLOAT, MPI_SUM, 0,
                 MPI_COMM_WORLD);
      if (comm->rank() == 0) {
        EXPECT_LE(max_difference(sum, expected), 1e-5) << describe(options);
      }
    }
  }
}

// The pieces of the interleaved rows travel cropped to the rows from their first non-blank one
// to their last: frames whose objects span other rows, a blank frame and a frame of every row
// in turn, each against serial, so that what an earlier frame left in the rows outside a crop
// is cleared. On the root a frame of few rows moves fewer pixels than the pieces hold.
TEST(Compositor, RowPiecesTravelCroppedToTheirRowsAcrossFrames) {
  auto comm = make_world_communicator();
  const int p = comm->size(), me = comm->rank();
  const std::vector<int> order = shuffled(p, 12);
  const auto band = [&](std::int64_t y0, std::int64_t y1) {  // this rank's block in rows [y0, y1)
    Image<RGBA32> image(kWidth, kHeight);
    const float a = 0.2f + 0.1f * static_cast<float>(me % 5);
    for (std::int64_t y = y0; y < y1; ++y)
      for (std::int64_t x = 3 + me % 7; x < kWidth - 2; ++x) image.at(x, y) = RGBA32{{0.5f * a, 0.3f * a, 0.1f * a, a}};
    return image;
  };
  const std::vector<Image<RGBA32>> frames{band(5, 21), band(30, 41), Image<RGBA32>(kWidth, kHeight),
                                          frame_image(me, 0), band(0, 3), band(40, 43)};
  for (const char* name : {"bslc", "bsir-full", "bsir-brc", "bsir-auto"}) {
    Compositor<RGBA32> compositor(*comm, kWidth, kHeight, {parse_method(name), order});
    for (std::size_t f = 0; f < frames.size(); ++f) {
      const Image<RGBA32> expected = composite(*comm, frames[f], {parse_method("serial"), order}).image;
      const auto& frame = compositor.composite(std::span<const RGBA32>(frames[f].data(), frames[f].pixels().size()));
      if (me != 0) continue;
      EXPECT_LE(max_difference(as_image(frame.image), expected), 1e-6) << name << " frame " << f;
      if (f == 1 && p > 1) {  // 11 of 43 rows: the root receives at most the others' share of them
        EXPECT_LE(frame.passes.gather_moved, 11 * kWidth) << name;
      }
    }
  }
}

TEST(Compositor, GathersOnAnyRoot) {
  auto comm = make_world_communicator();
  const int p = comm->size();
  const std::vector<int> order = shuffled(p, 10);
  Image<RGBA32> expected = serial_of(*comm, 1, order);
  if (comm->rank() != 0) expected = Image<RGBA32>(kWidth, kHeight);
  MPI_Bcast(expected.data(), static_cast<int>(kWidth * kHeight * 4), MPI_FLOAT, 0, MPI_COMM_WORLD);
  for (const char* name : {"bsbrc", "bslc", "radixk-auto", "direct-brc", "bs"}) {
    Compositor<RGBA32> compositor(*comm, kWidth, kHeight, {parse_method(name), order});
    for (int root : {p - 1, p / 2, 0}) {
      const Image<RGBA32> mine = frame_image(comm->rank(), 1);
      const auto& frame =
          compositor.composite(std::span<const RGBA32>(mine.data(), mine.pixels().size()), {}, FrameTarget{root});
      if (comm->rank() != root) {
        EXPECT_TRUE(frame.image.empty());
        continue;
      }
      EXPECT_LE(max_difference(as_image(frame.image), expected), 1e-5) << name << " root " << root;
      EXPECT_EQ(static_cast<int>(frame.all.size()), p);
    }
  }
}

// With parts by content a compositor plans again when the ranks' bounding rectangles change (a
// frame against b), which allocates the plan; later calls on the same rectangles allocate
// nothing, and with fixed parts no later call does.
TEST(Compositor, LaterCallsAllocateNothing) {
  auto comm = make_world_communicator();
  const std::vector<int> order = shuffled(comm->size(), 11);
  const Image<RGBA32> a = frame_image(comm->rank(), 0), b = frame_image(comm->rank(), 1);
  for (const char* name : {"bsbrc", "bslc", "radixk-auto", "direct-brc", "bs", "bsbr", "bsi-brc", "radixk-rle"}) {
    for (const PartChoice parts : {PartChoice::automatic, PartChoice::fixed}) {
      CompositeOptions options{parse_method(name), order};
      options.parts = parts;
      const bool by_content = parts_by_content(options) && comm->size() > 1;
      const Image<RGBA32>& second = by_content ? a : b;
      for (const FrameTarget target : {FrameTarget{0, false}, FrameTarget{0, true}}) {
        allocations = 0;
        counting = true;
        Compositor<RGBA32> compositor(*comm, kWidth, kHeight, options);
        counting = false;
        EXPECT_GT(allocations.load(), 0) << "the count sees the compositor's own buffers";
        const auto call = [&](const Image<RGBA32>& image) {
          compositor.composite(std::span<const RGBA32>(image.data(), image.pixels().size()), order, target);
        };
        call(a);
        call(second);
        allocations = 0;
        counting = true;
        call(a);
        call(second);
        call(a);
        counting = false;
        EXPECT_EQ(allocations.load(), 0) << name << " parts " << part_choice_name(parts)
                                         << (target.keep_distributed ? " distributed" : " gathered");
      }
    }
  }
}

// The caller's pixels are read where they are and the pieces land in place: frame after frame
// (so over what earlier frames left), the result equals the simulator's to the bit, and so
// does a piece kept distributed.
TEST(Compositor, CallsOnTheCallersPixelsEqualTheSimulatorBitForBit) {
  auto comm = make_world_communicator();
  const int p = comm->size(), me = comm->rank();
  const std::vector<int> order = shuffled(p, 12);
  for (CompositeOptions options : methods()) {
    options.order = order;
    Compositor<RGBA32> compositor(*comm, kWidth, kHeight, options);
    for (const int f : {0, 1, 2, 0}) {
      std::vector<Image<RGBA32>> subimages;
      for (int r = 0; r < p; ++r) subimages.push_back(frame_image(r, f));
      const Image<RGBA32> expected = simulate(subimages, options).image;
      for (const bool distributed : {false, true}) {
        const Image<RGBA32>& mine = subimages[static_cast<std::size_t>(me)];
        const auto& frame = compositor.composite(std::span<const RGBA32>(mine.data(), mine.pixels().size()), {},
                                                 FrameTarget{0, distributed});
        if (distributed) {
          std::int64_t differing = 0;
          for_each_span(frame.piece, frame.piece.rect, kWidth, [&](const Span& s) {
            for (std::int64_t i = 0; i < s.count; ++i) {
              const auto at = static_cast<std::size_t>(s.start + i * s.step);
              differing += std::memcmp(&frame.pixels[at], &expected.data()[at], sizeof(RGBA32)) != 0;
            }
          });
          EXPECT_EQ(differing, 0) << describe(options) << " frame " << f << " kept on rank " << me;
        } else if (me == 0) {
          ASSERT_EQ(frame.image.size(), expected.pixels().size());
          EXPECT_EQ(std::memcmp(frame.image.data(), expected.data(), frame.image.size_bytes()), 0)
              << describe(options) << " frame " << f;
        }
      }
    }
  }
}

// A tall image splits across rows first: pieces of whole rows land in place, and their cropped
// rectangles, which are not whole rows, are staged.
TEST(Compositor, TallImagesGatherWholeRowPiecesAndTheirCrops) {
  auto comm = make_world_communicator();
  const int me = comm->rank();
  const std::vector<int> order = shuffled(comm->size(), 13);
  for (const char* name : {"bs", "bsbr", "bsbrc", "radixk-auto", "bslc"}) {
    Compositor<RGBA32> compositor(*comm, 29, 37, {parse_method(name), order});
    for (const std::uint32_t seed : {1u, 2u}) {
      const Image<RGBA32> mine = random_sparse_image<RGBA32>(29, 37, 77u * seed + static_cast<std::uint32_t>(me));
      const Image<RGBA32> expected = composite(*comm, Image<RGBA32>(mine), {parse_method("serial"), order}).image;
      const auto& frame = compositor.composite(std::span<const RGBA32>(mine.data(), mine.pixels().size()));
      if (me != 0) continue;
      Image<RGBA32> got(29, 37);
      std::copy(frame.image.begin(), frame.image.end(), got.data());
      EXPECT_LE(max_difference(got, expected), 1e-5) << name << " seed " << seed;
    }
  }
}

// A cropped piece of whole rows travels as the rows its crop spans when the crop is at least
// half their width (they land in place on the root): here every rank's content moves from the
// left of a tall image to the right and back, in the same rows, so that the rows of a later call
// hold the place of an earlier call's pixels beside the crop, which must arrive blank. (A row
// short of the crop fails this test.)
TEST(Compositor, PiecesTravelAsWholeRowsBesideWhatEarlierCallsLeft) {
  auto comm = make_world_communicator();
  const int me = comm->rank();
  constexpr std::int64_t w = 40, h = 64;
  const auto blob = [&](std::int64_t x0, std::int64_t x1) {
    Image<RGBA32> image(w, h);
    for (std::int64_t y = 4; y < 60; ++y)
      for (std::int64_t x = x0; x < x1; ++x) {
        const float a = 0.2f + 0.05f * static_cast<float>((me + x + y) % 7);
        image.at(x, y) = RGBA32{{0.5f * a, 0.25f * a, a * static_cast<float>(me % 3) / 3.0f, a}};
      }
    return image;
  };
  const Image<RGBA32> left = blob(0, 16), right = blob(18, 39);
  for (const char* name : {"bsbrc", "bsbr", "radixk-auto", "radixk-brc"}) {
    Compositor<RGBA32> compositor(*comm, w, h, {parse_method(name)});
    for (const Image<RGBA32>* mine : {&left, &right, &left}) {
      const Image<RGBA32> expected = composite(*comm, Image<RGBA32>(*mine), {parse_method("serial")}).image;
      const auto& frame = compositor.composite(std::span<const RGBA32>(mine->data(), mine->pixels().size()));
      if (me != 0) continue;
      Image<RGBA32> got(w, h);
      std::copy(frame.image.begin(), frame.image.end(), got.data());
      EXPECT_LE(max_difference(got, expected), 1e-5) << name << (mine == &left ? " left" : " right");
    }
  }
}

// The memory a second call moves, counted by pass (CompositeFrame::passes): no copy in or out
// of the colour pixels, nothing decoded in the gather, and for bs at a power of two nothing but
// one read (the encoders') of every pixel a rank sends and one write (the decoders') of every
// pixel it receives.
// The counts are printed on every rank (docs/performance.md cites them).
TEST(Compositor, SecondCallMakesNoCopyInOrOutAndDecodesNothingInTheGather) {
  auto comm = make_world_communicator();
  const int p = comm->size(), me = comm->rank();
  const std::int64_t n = kWidth * kHeight;
  const bool power_of_two = (p & (p - 1)) == 0;
  const Image<RGBA32> a = frame_image(me, 0), b = frame_image(me, 1);
  for (const char* name : {"bs", "bsbr", "bsbrc", "bslc", "bsi-rle", "bsi-full", "radixk-auto", "direct-brc"}) {
    Compositor<RGBA32> compositor(*comm, kWidth, kHeight, {parse_method(name), {}});
    // Parts by content plan again (and allocate) when the rectangles change: b twice for them.
    const bool by_content = parts_by_content({parse_method(name), {}}) && p > 1;
    const Image<RGBA32>& first = by_content ? b : a;
    compositor.composite(std::span<const RGBA32>(first.data(), first.pixels().size()));
    allocations = 0;
    counting = true;
    const auto& frame = compositor.composite(std::span<const RGBA32>(b.data(), b.pixels().size()));
    counting = false;
    EXPECT_EQ(allocations.load(), 0) << name;
    const PixelPasses& c = frame.passes;
    std::printf("passes %s P=%d rank %d: bounds %.3f copied_in %.3f cleared %.3f reordered %.3f encoded %.3f "
                "combined %.3f gather_moved %.3f gather_copied %.3f gather_decoded %.3f copied_out %.3f cpu %.3f\n",
                name, p, me, double(c.bounds_scanned) / n, double(c.copied_in) / n, double(c.cleared) / n,
                double(c.reordered) / n, double(c.encoded) / n, double(c.combined) / n, double(c.gather_moved) / n,
                double(c.gather_copied) / n, double(c.gather_decoded) / n, double(c.copied_out) / n, double(c.cpu()) / n);
    EXPECT_EQ(c.gather_decoded, 0) << name;
    EXPECT_EQ(c.copied_out, 0) << name;
    EXPECT_LT(c.copied_in, n) << name;
    // The rectangle methods make no pass over the whole subimage to find its bounds: round 1
    // finds each region's own rectangle, and what only the searches read is the blank rest, less
    // than the image unless the subimage is blank. (Parts by content search the whole subimage
    // first, then each region within its rectangle: the blank rest is still read once.)
    const Method spec = parse_method(name);
    if (p > 1 && uses_rect(spec.encoding) && !spec.serial) {
      EXPECT_LE(c.bounds_scanned, n) << name;
      if (!bounding_rect(b).empty()) {
        EXPECT_LT(c.bounds_scanned, n) << name;
      }
    }
    // The interleaved rows (bslc) read the caller's pixels where they lie and land every piece
    // in place: nothing reordered, searched, copied in or copied in the gather.
    if (std::string(name) == "bslc") {
      EXPECT_EQ(c.reordered + c.gather_copied, 0) << name;
    }
    if (std::string(name) == "bs" && power_of_two && p > 1) {
      const Plan plan = compositor_plan(*comm, name);
      std::int64_t received = 0;
      for (const Round& r : plan.rounds)
        for (const Transfer& t : r.receives) received += pixel_count(t.region, kWidth);
      EXPECT_EQ(c.copied_in + c.cleared + c.bounds_scanned + c.reordered, 0) << name;
      EXPECT_EQ(c.encoded, n - pixel_count(plan.result, kWidth)) << name;
      EXPECT_EQ(c.combined, received) << name;
    }
  }
}

// Alone, a rank's subimage is the final image: no copy, no gather, no bytes.
TEST(Compositor, OneRankReturnsTheCallersPixels) {
  auto comm = make_world_communicator();
  if (comm->size() != 1) GTEST_SKIP() << "for P = 1";
  const Image<RGBA32> mine = frame_image(0, 0);
  for (const char* name : {"bsbrc", "bslc", "radixk-auto", "direct-brc", "bs"}) {
    Compositor<RGBA32> compositor(*comm, kWidth, kHeight, {parse_method(name), {}});
    for (const FrameTarget target : {FrameTarget{0, false}, FrameTarget{0, true}}) {
      const auto& frame = compositor.composite(std::span<const RGBA32>(mine.data(), mine.pixels().size()), {}, target);
      EXPECT_EQ(frame.pixels.data(), mine.data()) << name;
      if (!target.keep_distributed) {
        EXPECT_EQ(frame.image.data(), mine.data()) << name;
      }
      EXPECT_EQ(frame.piece, whole_image(kWidth, kHeight));
      EXPECT_EQ(frame.stats.t_gather, 0.0);
      EXPECT_EQ(frame.summary.bytes_sent, 0);
    }
    EXPECT_EQ(max_difference(compositor.release_image(), mine), 0.0) << name;
  }
}

TEST(Compositor, RefusesWrongPixelCountRootAndOrderOnEveryRank) {
  auto comm = make_world_communicator();
  Compositor<GA32> compositor(*comm, 4, 4, {parse_method("bsbrc"), {}});
  std::vector<GA32> pixels(15);
  EXPECT_THROW(compositor.composite(pixels), std::invalid_argument);
  pixels.resize(16);
  EXPECT_THROW(compositor.composite(pixels, {}, FrameTarget{comm->size()}), std::invalid_argument);
  std::vector<int> order(static_cast<std::size_t>(comm->size()), 0);
  if (comm->size() == 1) order = {1};
  EXPECT_THROW(compositor.composite(pixels, order), std::invalid_argument);
  // Still usable after refusing.
  const auto& frame = compositor.composite(pixels);
  if (comm->rank() == 0) {
    EXPECT_EQ(frame.image.size(), 16u);
  }
}

}  // namespace
}  // namespace sortlast
