#include "sortlast/io/stats_json.hpp"

#include <algorithm>

namespace sortlast {

nlohmann::json stats_to_json(const Method& method, PixelFormat format, std::int64_t width, std::int64_t height,
                             const std::vector<RankStats>& all, const Summary& summary) {
  nlohmann::json per_rank = nlohmann::json::array();
  for (const RankStats& r : all) {
    nlohmann::json stages = nlohmann::json::array();
    for (const StageStats& s : r.stages)
      stages.push_back({{"bytes_sent", s.bytes_sent},
                        {"bytes_received", s.bytes_received},
                        {"messages_sent", s.messages_sent},
                        {"pixels_composited", s.pixels_composited},
                        {"t_encode", s.t_encode},
                        {"t_composite", s.t_composite},
                        {"t_comm", s.t_comm}});
    per_rank.push_back({{"rank", r.rank},
                        {"bytes_sent", r.bytes_sent()},
                        {"bytes_received", r.bytes_received()},
                        {"pixels_composited", r.pixels_composited()},
                        {"t_comp", r.t_comp()},
                        {"t_comm", r.t_comm()},
                        {"t_gather", r.t_gather},
                        {"t_frame", r.t_frame},
                        {"stages", stages}});
  }
  return {{"method", method_name(method)},
          {"ranks", all.size()},
          {"width", width},
          {"height", height},
          {"format", format_name(format)},
          {"pixel_bytes", format_bytes(format)},
          {"t_comp", summary.t_comp},
          {"t_comm", summary.t_comm},
          {"t_total", summary.t_total},
          {"t_gather", summary.t_gather},
          {"t_frame", summary.t_frame},
          {"m_max", summary.m_max},
          {"bytes_sent", summary.bytes_sent},
          {"per_rank", per_rank}};
}

double median(std::vector<double> values) {
  if (values.empty()) return 0;
  std::sort(values.begin(), values.end());
  const std::size_t n = values.size();
  return n % 2 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

nlohmann::json stats_to_json(const Method& method, PixelFormat format, std::int64_t width, std::int64_t height,
                             const std::vector<RankStats>& last_run, const std::vector<Summary>& runs) {
  nlohmann::json out = stats_to_json(method, format, width, height, last_run, runs.back());
  const auto median_of = [&](double Summary::*field) {
    std::vector<double> v;
    for (const Summary& s : runs) v.push_back(s.*field);
    return median(v);
  };
  out["t_comp"] = median_of(&Summary::t_comp);
  out["t_comm"] = median_of(&Summary::t_comm);
  out["t_total"] = median_of(&Summary::t_total);
  out["t_gather"] = median_of(&Summary::t_gather);
  out["t_frame"] = median_of(&Summary::t_frame);
  out["repeat"] = runs.size();
  nlohmann::json list = nlohmann::json::array();
  for (const Summary& s : runs)
    list.push_back({{"t_comp", s.t_comp}, {"t_comm", s.t_comm}, {"t_total", s.t_total}, {"t_gather", s.t_gather},
                    {"t_frame", s.t_frame}, {"m_max", s.m_max}});
  out["runs"] = list;
  return out;
}

}  // namespace sortlast
