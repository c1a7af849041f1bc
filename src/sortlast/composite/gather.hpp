// Steps shared by the compositing methods after their last stage.
#pragma once

#include <cstring>

#include "sortlast/composite/compositor.hpp"

namespace sortlast {

// Collects every rank's RankStats on rank 0 into result.all and result.summary.
template <class P>
void gather_statistics(Communicator& comm, CompositeResult<P>& result) {
  const std::vector<double> flat = serialize(result.stats);
  std::vector<Bytes> all;
  comm.gather(std::as_bytes(std::span(flat)), all, 0);
  if (comm.rank() != 0) return;
  for (const Bytes& b : all) {
    std::vector<double> v(b.size() / sizeof(double));
    std::memcpy(v.data(), b.data(), v.size() * sizeof(double));
    result.all.push_back(deserialize_rank_stats(v));
  }
  result.summary = summarize(result.all);
}

}  // namespace sortlast
