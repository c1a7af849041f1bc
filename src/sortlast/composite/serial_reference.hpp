// The reference method `serial`: every rank sends its whole image to rank 0, which composites
// them strictly front to back into a blank accumulator, with the operator of the pixel type
// (composite_pixels: over, or nearest-wins depth with the earlier rank in the order winning
// ties). Deliberately independent of schedules and encodings, so that tests can hold every other
// method against it.
#pragma once

#include "sortlast/composite/compositor.hpp"

namespace sortlast {

// As composite(), for `serial`; `order` is a validated permutation of the ranks.
template <class P>
CompositeResult<P> serial_composite(Communicator& comm, Image<P> local, const std::vector<int>& order);

}  // namespace sortlast
