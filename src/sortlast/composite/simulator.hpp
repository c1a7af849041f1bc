// The scaling simulator: runs a method for P virtual ranks inside one process, doing the real
// encoding and compositing of every rank but delivering messages in memory. Its images and
// byte counts are exactly those of an MPI run with the same subimages and options; its times
// are the pixel work alone (t_comm is 0: use a NetworkModel for communication).
#pragma once

#include <vector>

#include "sortlast/composite/compositor.hpp"

namespace sortlast {

template <class P>
struct SimulationResult {
  Image<P> image;              // the final image
  std::vector<RankStats> all;  // every virtual rank's measurements
  Summary summary;
};

// Composites subimages[r] as rank r's subimage, for subimages.size() virtual ranks. Throws
// std::invalid_argument as composite() does.
template <class P>
SimulationResult<P> simulate(std::vector<Image<P>> subimages, const CompositeOptions& options);

}  // namespace sortlast
