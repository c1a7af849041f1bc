#include "sortlast/comm/communicator.hpp"

#include <cstdio>
#include <limits>
#include <stdexcept>

namespace sortlast {

void Communicator::reduce_all(std::span<std::int64_t> values, Reduction op) {
  for (std::int64_t& v : values) v = op == Reduction::min ? min(v) : sum(v);
}

void Communicator::broadcast_waiting(Bytes& data, int root, std::chrono::microseconds,
                                     const std::function<void()>&) {
  broadcast(data, root);
}

std::unique_ptr<Communicator> Communicator::split(bool) {
  throw std::logic_error("this communicator cannot be split");
}

bool any_rank_failed(Communicator& comm, const std::string& error) {
  const std::int64_t none = std::numeric_limits<std::int64_t>::max();
  const std::int64_t first = comm.min(error.empty() ? none : std::int64_t{comm.rank()});
  if (first == none) return false;
  if (first == comm.rank()) {
    std::fprintf(stderr, "sortlast: error: %s\n", error.c_str());
    std::fflush(stderr);
  }
  return true;
}

}  // namespace sortlast
