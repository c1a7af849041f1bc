// Compositing statistics as JSON, in the keys the README documents (method, ranks, width,
// height, pixel_bytes, t_comp, t_comm, t_total, t_gather, t_frame, m_max, bytes_sent, per_rank).
#pragma once

#include <nlohmann/json.hpp>

#include "sortlast/composite/method.hpp"
#include "sortlast/composite/statistics.hpp"
#include "sortlast/image/pixel.hpp"

namespace sortlast {

// The statistics of one compositing run. `all` holds one entry per rank, as on rank 0 after
// composite(); `summary` is summarize(all).
nlohmann::json stats_to_json(const Method& method, PixelFormat format, std::int64_t width, std::int64_t height,
                             const std::vector<RankStats>& all, const Summary& summary);

// The same for `runs` repetitions of compositing the same subimages: the top-level times are the
// medians over the runs, "runs" lists every run's totals (the first, cold one included), and
// per_rank is the last run's.
nlohmann::json stats_to_json(const Method& method, PixelFormat format, std::int64_t width, std::int64_t height,
                             const std::vector<RankStats>& last_run, const std::vector<Summary>& runs);

// The median of `values` (the mean of the middle two for an even count); 0 when empty.
double median(std::vector<double> values);

}  // namespace sortlast
