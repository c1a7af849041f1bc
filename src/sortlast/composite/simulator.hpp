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

// Whether virtual ranks give blank memory pages back after each round (the result is the same
// either way): `automatic` does so when the encoding writes blank pixels (full, rect, auto) and
// all ranks' images together would take more than an eighth of memory.
enum class PagePolicy { automatic, keep, release };

// The machine's physical memory in bytes.
double physical_memory_bytes();

// Gives back to the system the memory pages of `image` that the pixels of `area` lie on and that
// hold only zero bytes, so that thousands of virtual ranks occupy memory only where they hold
// non-blank pixels (such a page reads as zeros again later). Does nothing to images too small
// for pages of their own (see ZeroedAllocator). Not timed: a real rank would not do it.
template <class P>
void release_blank_pages(Image<P>& image, const Rect& area);

// Composites subimages[r] as rank r's subimage, for subimages.size() virtual ranks. Throws
// std::invalid_argument as composite() does.
template <class P>
SimulationResult<P> simulate(std::vector<Image<P>> subimages, const CompositeOptions& options,
                             PagePolicy pages = PagePolicy::automatic);

}  // namespace sortlast
