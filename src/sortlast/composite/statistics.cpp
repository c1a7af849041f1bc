#include "sortlast/composite/statistics.hpp"

#include <algorithm>
#include <stdexcept>

namespace sortlast {

double RankStats::t_comp() const {
  double t = 0;
  for (const StageStats& s : stages) t += s.t_encode + s.t_composite;
  return t;
}

double RankStats::t_encode() const {
  double t = 0;
  for (const StageStats& s : stages) t += s.t_encode;
  return t;
}

double RankStats::t_composite() const {
  double t = 0;
  for (const StageStats& s : stages) t += s.t_composite;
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
    out.t_frame = std::max(out.t_frame, r.t_frame);
    out.m_max = std::max(out.m_max, r.bytes_received());
    out.bytes_sent += r.bytes_sent();
  }
  return out;
}

namespace {
constexpr std::size_t kHeader = 4;  // rank, stage count, t_gather, t_frame
constexpr std::size_t kPerStage = 8;
}  // namespace

std::size_t serialized_length(std::size_t stages) { return kHeader + stages * kPerStage; }

void serialize_into(const RankStats& stats, std::span<double> flat) {
  if (flat.size() != serialized_length(stats.stages.size()))
    throw std::logic_error("statistics record buffer of the wrong length");
  flat[0] = static_cast<double>(stats.rank);
  flat[1] = static_cast<double>(stats.stages.size());
  flat[2] = stats.t_gather;
  flat[3] = stats.t_frame;
  double* v = flat.data() + kHeader;
  for (const StageStats& s : stats.stages) {
    const double fields[kPerStage] = {static_cast<double>(s.bytes_sent),        static_cast<double>(s.bytes_received),
                                      static_cast<double>(s.messages_sent),     static_cast<double>(s.messages_received),
                                      static_cast<double>(s.pixels_composited), s.t_encode,
                                      s.t_composite,                            s.t_comm};
    std::copy(fields, fields + kPerStage, v);
    v += kPerStage;
  }
}

void deserialize_into(std::span<const double> flat, RankStats& into) {
  if (flat.size() < kHeader) throw std::runtime_error("statistics record too short");
  const auto n = static_cast<std::size_t>(flat[1]);
  if (flat.size() != serialized_length(n)) throw std::runtime_error("statistics record of the wrong length");
  into.rank = static_cast<int>(flat[0]);
  into.t_gather = flat[2];
  into.t_frame = flat[3];
  into.stages.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double* v = flat.data() + kHeader + i * kPerStage;
    into.stages[i] = {static_cast<std::int64_t>(v[0]), static_cast<std::int64_t>(v[1]),
                      static_cast<std::int64_t>(v[2]), static_cast<std::int64_t>(v[3]),
                      static_cast<std::int64_t>(v[4]), v[5], v[6], v[7]};
  }
}

std::vector<double> serialize(const RankStats& stats) {
  std::vector<double> flat(serialized_length(stats.stages.size()));
  serialize_into(stats, flat);
  return flat;
}

RankStats deserialize_rank_stats(const std::vector<double>& flat) {
  RankStats r;
  deserialize_into(flat, r);
  return r;
}

}  // namespace sortlast
