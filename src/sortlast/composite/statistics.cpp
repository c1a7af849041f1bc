#include "sortlast/composite/statistics.hpp"

#include <algorithm>
#include <stdexcept>

namespace sortlast {

double RankStats::t_comp() const {
  double t = 0;
  for (const StageStats& s : stages) t += s.t_encode + s.t_composite;
  return t;
}

double RankStats::t_comm() const {
  double t = 0;
  for (const StageStats& s : stages) t += s.t_comm;
  return t;
}

std::int64_t RankStats::bytes_sent() const {
  std::int64_t n = 0;
  for (const StageStats& s : stages) n += s.bytes_sent;
  return n;
}

std::int64_t RankStats::bytes_received() const {
  std::int64_t n = 0;
  for (const StageStats& s : stages) n += s.bytes_received;
  return n;
}

std::int64_t RankStats::pixels_composited() const {
  std::int64_t n = 0;
  for (const StageStats& s : stages) n += s.pixels_composited;
  return n;
}

Summary summarize(const std::vector<RankStats>& ranks) {
  Summary out;
  for (const RankStats& r : ranks) {
    out.t_comp = std::max(out.t_comp, r.t_comp());
    out.t_comm = std::max(out.t_comm, r.t_comm());
    out.t_total = std::max(out.t_total, r.t_comp() + r.t_comm());
    out.t_gather = std::max(out.t_gather, r.t_gather);
    out.m_max = std::max(out.m_max, r.bytes_received());
    out.bytes_sent += r.bytes_sent();
  }
  return out;
}

namespace {
constexpr std::size_t kHeader = 3;  // rank, stage count, t_gather
constexpr std::size_t kPerStage = 8;
}  // namespace

std::vector<double> serialize(const RankStats& stats) {
  std::vector<double> flat{static_cast<double>(stats.rank), static_cast<double>(stats.stages.size()), stats.t_gather};
  for (const StageStats& s : stats.stages) {
    flat.insert(flat.end(), {static_cast<double>(s.bytes_sent), static_cast<double>(s.bytes_received),
                             static_cast<double>(s.messages_sent), static_cast<double>(s.messages_received),
                             static_cast<double>(s.pixels_composited), s.t_encode,
                             s.t_composite, s.t_comm});
  }
  return flat;
}

RankStats deserialize_rank_stats(const std::vector<double>& flat) {
  if (flat.size() < kHeader) throw std::runtime_error("statistics record too short");
  RankStats r;
  r.rank = static_cast<int>(flat[0]);
  const auto n = static_cast<std::size_t>(flat[1]);
  r.t_gather = flat[2];
  if (flat.size() != kHeader + n * kPerStage) throw std::runtime_error("statistics record of the wrong length");
  for (std::size_t i = 0; i < n; ++i) {
    const double* v = flat.data() + kHeader + i * kPerStage;
    r.stages.push_back({static_cast<std::int64_t>(v[0]), static_cast<std::int64_t>(v[1]),
                        static_cast<std::int64_t>(v[2]), static_cast<std::int64_t>(v[3]),
                        static_cast<std::int64_t>(v[4]), v[5], v[6], v[7]});
  }
  return r;
}

}  // namespace sortlast
