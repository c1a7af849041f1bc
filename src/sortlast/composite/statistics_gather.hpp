// Every rank's RankStats to the root once a frame is done, into records kept across frames.
#pragma once

#include <vector>

#include "sortlast/comm/communicator.hpp"
#include "sortlast/composite/statistics.hpp"

namespace sortlast {

class StatisticsGather {
 public:
  static constexpr int kStatsTag = 901;

  // Sizes the records for `ranks` ranks of `stages` stages each (they only grow): the later
  // gathers allocate nothing.
  void size_for(int ranks, std::size_t stages) {
    const std::size_t record = serialized_length(stages);
    mine_.assign(record, 0.0);
    records_.assign(record * static_cast<std::size_t>(ranks), 0.0);
    all_.resize(static_cast<std::size_t>(ranks));
    handles_.assign(static_cast<std::size_t>(ranks), Communicator::kNoRequest);
  }

  // Sends `stats` to `root`; on the root, every rank's statistics are then in all().
  void gather(Communicator& comm, int root, const RankStats& stats) {
    const int ranks = comm.size(), me = comm.rank();
    serialize_into(stats, mine_);
    const std::size_t n = mine_.size();
    if (me != root) {
      Communicator::RequestHandle h = comm.post_send(root, std::as_bytes(std::span(mine_)), kStatsTag);
      comm.wait_all(std::span(&h, 1));
      return;
    }
    for (int r = 0; r < ranks; ++r) {
      double* record = records_.data() + static_cast<std::size_t>(r) * n;
      if (r == me) std::copy(mine_.begin(), mine_.end(), record);
      else
        handles_[static_cast<std::size_t>(r)] =
            comm.post_receive(r, std::as_writable_bytes(std::span(record, n)), kStatsTag);
    }
    comm.wait_all(handles_);
    for (int r = 0; r < ranks; ++r)
      deserialize_into(std::span<const double>(records_.data() + static_cast<std::size_t>(r) * n, n),
                       all_[static_cast<std::size_t>(r)]);
  }

  // Every rank's statistics after a gather, on the root.
  const std::vector<RankStats>& all() const { return all_; }

 private:
  std::vector<double> mine_, records_;
  std::vector<Communicator::RequestHandle> handles_;
  std::vector<RankStats> all_;
};

}  // namespace sortlast
