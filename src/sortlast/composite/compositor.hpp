// The compositing driver: every rank passes its full-size subimage; rank 0 gets the final image.
#pragma once

#include <vector>

#include "sortlast/comm/communicator.hpp"
#include "sortlast/composite/method.hpp"
#include "sortlast/composite/statistics.hpp"
#include "sortlast/image/image.hpp"

namespace sortlast {

struct CompositeOptions {
  Method method;
  // Ranks front to back: order[0] is nearest the viewer. Empty means 0, 1, ..., P-1.
  std::vector<int> order;
};

template <class P>
struct CompositeResult {
  Image<P> image;               // the final image on rank 0; empty on other ranks
  RankStats stats;              // this rank's measurements
  std::vector<RankStats> all;   // every rank's measurements, on rank 0 only
  Summary summary;              // totals over ranks, on rank 0 only
};

// Composites the subimages of all ranks of `comm` with "over" in `options.order`. Every rank must
// pass an image of the same size. Throws std::invalid_argument (on every rank alike) for a
// process count the method's schedule does not support or an order that is not a permutation.
// `local` is consumed: it becomes the working buffer.
template <class P>
CompositeResult<P> composite(Communicator& comm, Image<P> local, const CompositeOptions& options);

}  // namespace sortlast
