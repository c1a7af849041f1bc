// A latency-bandwidth model of the network, to put message sizes measured on one machine (where
// MPI moves bytes through shared memory) in terms of a real interconnect.
#pragma once

#include <string>
#include <vector>

#include "sortlast/composite/statistics.hpp"

namespace sortlast {

struct NetworkModel {
  std::string name;
  double latency = 0;           // Ts: seconds per message
  double seconds_per_byte = 0;  // Tc: seconds per byte
};

// The IBM SP2 of the paper: 40 us latency and 40 MB/s (published figures for MPI over its High
// Performance Switch), and a current cluster interconnect: 1 us and 12.5 GB/s (100 Gb/s).
NetworkModel sp2_network();
NetworkModel cluster_network();

// Sum over rounds of the largest over ranks of latency x messages received + bytes received x
// seconds per byte: the time of a run whose rounds are separated by the slowest receiver.
double modelled_comm_time(const std::vector<RankStats>& ranks, const NetworkModel& network);

}  // namespace sortlast
