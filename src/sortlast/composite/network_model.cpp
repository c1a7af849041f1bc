#include "sortlast/composite/network_model.hpp"

#include <algorithm>

namespace sortlast {

NetworkModel sp2_network() { return {"sp2", 40e-6, 1.0 / 40e6}; }
NetworkModel cluster_network() { return {"cluster", 1e-6, 1.0 / 12.5e9}; }

double modelled_comm_time(const std::vector<RankStats>& ranks, const NetworkModel& network) {
  std::size_t rounds = 0;
  for (const RankStats& r : ranks) rounds = std::max(rounds, r.stages.size());
  double total = 0;
  for (std::size_t k = 0; k < rounds; ++k) {
    double slowest = 0;
    for (const RankStats& r : ranks) {
      if (k >= r.stages.size()) continue;
      const StageStats& s = r.stages[k];
      slowest = std::max(slowest, network.latency * static_cast<double>(s.messages_received) +
                                      network.seconds_per_byte * static_cast<double>(s.bytes_received));
    }
    total += slowest;
  }
  return total;
}

}  // namespace sortlast
