// The compositing driver: every rank passes its full-size subimage; rank 0 gets the final image.
#pragma once

#include <vector>

#include "sortlast/comm/communicator.hpp"
#include "sortlast/composite/method.hpp"
#include "sortlast/composite/statistics.hpp"
#include "sortlast/image/image.hpp"
#include "sortlast/schedule/schedule.hpp"

namespace sortlast {

struct CompositeOptions {
  Method method;
  // Ranks front to back: order[0] is nearest the viewer. Empty means 0, 1, ..., P-1.
  std::vector<int> order = {};
  // How bs and bsi run on a process count that is not a power of two.
  Remainder remainder = Remainder::telescope;
  // radixk: the k of each round (product = P); empty means default_radix(P).
  std::vector<int> radix = {};
  // How pixels travel between ranks; compositing itself stays in the image's format.
  WireFormat wire = WireFormat::native;
  // over (the colour formats) or depth (rgbaz32 only; the order then only breaks ties, the rank
  // earlier in it winning, so without one the lower rank wins). With depth, blank pixels of the
  // result are all-zero bytes (mark_background writes them as depth +inf).
  Operator op = Operator::over;
};

// The schedule options of `options` (the method's schedule with its tuning).
ScheduleOptions schedule_options(const CompositeOptions& options);

// The plans of every rank for `options` on `ranks` ranks and a width x height image, after the
// checks composite() makes; throws std::invalid_argument as composite() does.
std::vector<Plan> plans_for(const CompositeOptions& options, int ranks, std::int64_t width, std::int64_t height,
                            PixelFormat format);

template <class P>
struct CompositeResult {
  Image<P> image;               // the final image on rank 0; empty on other ranks
  RankStats stats;              // this rank's measurements
  std::vector<RankStats> all;   // every rank's measurements, on rank 0 only
  Summary summary;              // totals over ranks, on rank 0 only
};

// Composites the subimages of all ranks of `comm` with `options.op` ("over" in `options.order`, or
// depth). Every rank must pass an image of the same size. Throws std::invalid_argument (on every
// rank alike) for options the process count or image does not allow, an order that is not a
// permutation, or an operator the pixel format does not take.
// `local` is consumed: it becomes the working buffer.
template <class P>
CompositeResult<P> composite(Communicator& comm, Image<P> local, const CompositeOptions& options);

}  // namespace sortlast
