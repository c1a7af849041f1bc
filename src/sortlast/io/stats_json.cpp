#include "sortlast/io/stats_json.hpp"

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
          {"m_max", summary.m_max},
          {"bytes_sent", summary.bytes_sent},
          {"per_rank", per_rank}};
}

}  // namespace sortlast
