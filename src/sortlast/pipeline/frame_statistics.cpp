#include "sortlast/pipeline/frame_statistics.hpp"

#include <algorithm>
#include <cstring>
#include <map>
#include <span>
#include <stdexcept>

#include "sortlast/image/image.hpp"
#include "sortlast/io/png.hpp"
#include "sortlast/io/stats_json.hpp"

namespace sortlast {

SubimageStats subimage_stats(const Image<RGBA32>& rendered, const Partition& part, const RenderStats& rstats) {
  SubimageStats mine;
  const double all = static_cast<double>(rendered.pixel_count());
  const std::int64_t nonblank = count_nonblank(rendered);
  const Rect rect = bounding_rect(rendered);
  mine.nonblank_fraction = static_cast<double>(nonblank) / all;
  mine.rect_fraction = static_cast<double>(rect.area()) / all;
  mine.rect_density = rect.area() > 0 ? static_cast<double>(nonblank) / static_cast<double>(rect.area()) : 0.0;
  mine.t_read = part.read_seconds;
  mine.t_partition = part.seconds;
  mine.t_render = rstats.seconds;
  mine.rays = static_cast<double>(rstats.rays);
  mine.samples = static_cast<double>(rstats.samples);
  mine.t_render_cpu = rstats.cpu_seconds;
  mine.t_prepare = rstats.prepare_seconds;
  mine.threads = rstats.threads;
  mine.shaded = static_cast<double>(rstats.shaded);
  mine.skipped_empty = static_cast<double>(rstats.skipped_empty);
  mine.skipped_terminated = static_cast<double>(rstats.skipped_terminated);
  mine.skipped_hull = static_cast<double>(rstats.skipped_hull);
  mine.lanes = static_cast<double>(rstats.lanes);
  mine.brick_bytes = static_cast<double>(rstats.brick_bytes);
  mine.brick_voxels = static_cast<double>(part.brick.voxel_count());
  return mine;
}

std::vector<SubimageStats> gather_subimage_stats(Communicator& comm, const SubimageStats& mine) {
  std::vector<Bytes> all;
  comm.gather(std::as_bytes(std::span(&mine, 1)), all, 0);
  std::vector<SubimageStats> out;
  for (const Bytes& b : all) {
    SubimageStats s;
    if (b.size() != sizeof s) throw std::runtime_error("malformed subimage statistics message");
    std::memcpy(&s, b.data(), sizeof s);
    out.push_back(s);
  }
  return out;
}

nlohmann::json frames_json(const std::vector<FrameTimes>& times, double orbit, double t_loop) {
  nlohmann::json list = nlohmann::json::array();
  std::vector<double> render, frame, composite, wall;
  // Rank 0's output times: each frame's entry has them, and the summary their medians as
  // median_<key>.
  const std::map<std::string, double FrameTimes::*> output_fields = {
      {"t_barrier", &FrameTimes::t_barrier},   {"t_agree", &FrameTimes::t_agree},
      {"t_convert", &FrameTimes::t_convert},   {"t_wait_writer", &FrameTimes::t_wait_writer},
      {"t_encode", &FrameTimes::t_encode},     {"t_write", &FrameTimes::t_write}};
  std::map<std::string, std::vector<double>> output_values;
  for (std::size_t f = 0; f < times.size(); ++f) {
    const FrameTimes& t = times[f];
    list.push_back({{"frame", f}, {"azimuth", t.azimuth}, {"t_render", t.t_render}, {"t_frame", t.t_frame},
                    {"t_composite", t.summary.t_frame}, {"t_wall", t.t_wall}, {"t_comp", t.summary.t_comp}, {"t_comm", t.summary.t_comm},
                    {"t_total", t.summary.t_total}, {"m_max", t.summary.m_max}, {"png_level", t.png_level}});
    for (const auto& [key, field] : output_fields) {
      list.back()[key] = t.*field;
      output_values[key].push_back(t.*field);
    }
    if (t.step >= 0) {
      nlohmann::json& entry = list.back();
      entry["step"] = t.step;
      entry["volume"] = t.volume;
      entry["min"] = t.min_value;
      entry["max"] = t.max_value;
      entry["t_read"] = t.t_read;
      entry["t_read_wait"] = t.t_read_wait;
      entry["read_overlapped"] = t.read_overlapped;
    }
    render.push_back(t.t_render);
    frame.push_back(t.t_frame);
    composite.push_back(t.summary.t_frame);
    wall.push_back(t.t_wall);
  }
  const double count = static_cast<double>(times.size());
  nlohmann::json summary = {{"count", times.size()}, {"orbit", orbit}, {"t_loop", t_loop},
                            {"frames_per_second", t_loop > 0 ? count / t_loop : 0.0}, {"median_t_render", median(render)},
                            {"median_t_frame", median(frame)}, {"median_t_composite", median(composite)},
                            {"median_t_wall", median(wall)}};
  // The mean beside the median: frames_per_second is count over the sum of the frames, so a few
  // slow views pull it below 1 / median_t_render even when nothing but rendering takes time.
  double render_sum = 0;
  for (double r : render) render_sum += r;
  summary["mean_t_render"] = times.empty() ? 0.0 : render_sum / count;
  for (const auto& [key, field] : output_fields) summary["median_" + key] = median(output_values[key]);
  return {{"frames", list}, {"frame_summary", summary}};
}

nlohmann::json render_statistics_json(const RunRecord& run) {
  const Partition& part = *run.part;
  const bool one_frame = run.times.size() == 1;
  nlohmann::json json = stats_to_json(run.method, run.format, run.width, run.height, run.last_all, run.runs);
  double t_partition = 0, t_render = 0, samples_all = 0, bytes_per_voxel = 0;
  nlohmann::json sub = nlohmann::json::array();
  for (std::size_t r = 0; r < run.subimages.size(); ++r) {
    const SubimageStats& s = run.subimages[r];
    t_partition = std::max(t_partition, s.t_partition);
    t_render = std::max(t_render, s.t_render);
    sub.push_back({{"rank", r},
                   {"nonblank_fraction", s.nonblank_fraction},
                   {"rect_fraction", s.rect_fraction},
                   {"rect_density", s.rect_density},
                   {"t_read", s.t_read},
                   {"t_partition", s.t_partition},
                   {"t_render", s.t_render},
                   {"rays", static_cast<std::int64_t>(s.rays)},
                   {"samples", static_cast<std::int64_t>(s.samples)},
                   {"shaded", static_cast<std::int64_t>(s.shaded)},
                   {"skipped_empty", static_cast<std::int64_t>(s.skipped_empty)},
                   {"skipped_terminated", static_cast<std::int64_t>(s.skipped_terminated)},
                   {"skipped_hull", static_cast<std::int64_t>(s.skipped_hull)},
                   {"lanes", static_cast<std::int64_t>(s.lanes)},
                   {"threads", static_cast<int>(s.threads)},
                   {"t_render_cpu", s.t_render_cpu},
                   {"t_prepare", s.t_prepare},
                   {"samples_per_second", s.t_render > 0 ? s.samples / s.t_render : 0.0},
                   {"brick_bytes_per_voxel", s.brick_voxels > 0 ? s.brick_bytes / s.brick_voxels : 0.0},
                   {"peak_rss_bytes", static_cast<std::int64_t>(s.peak_rss_bytes)},
                   {"brick_voxels", static_cast<std::int64_t>(s.brick_voxels)}});
    samples_all += s.samples;
    bytes_per_voxel = std::max(bytes_per_voxel, s.brick_voxels > 0 ? s.brick_bytes / s.brick_voxels : 0.0);
    if (json.contains("per_rank") && r < json["per_rank"].size()) {
      json["per_rank"][r]["nonblank_fraction"] = s.nonblank_fraction;
      json["per_rank"][r]["rect_fraction"] = s.rect_fraction;
      json["per_rank"][r]["t_render"] = s.t_render;
      json["per_rank"][r]["t_read"] = s.t_read;
      json["per_rank"][r]["t_partition"] = s.t_partition;
      json["per_rank"][r]["peak_rss_bytes"] = static_cast<std::int64_t>(s.peak_rss_bytes);
      json["per_rank"][r]["brick_voxels"] = static_cast<std::int64_t>(s.brick_voxels);
    }
  }
  const nlohmann::json frames = frames_json(run.times, run.orbit, run.t_loop);
  json["t_read"] = run.t_read;
  json["t_partition"] = t_partition;
  // One frame: its slowest rank's times; several: the medians over frames.
  json["t_render"] = one_frame ? t_render : frames["frame_summary"]["median_t_render"].get<double>();
  json["t_composite_wall"] = one_frame ? run.t_composite : frames["frame_summary"]["median_t_composite"].get<double>();
  json["threads"] = run.subimages.empty() ? 1 : static_cast<int>(run.subimages.front().threads);
  json["renderer"] = run.renderer;
  // The k-d tree's first cut (none for one brick): x, y or z.
  const int first_axis = part.tree.root().axis;
  json["kd_first_axis"] = first_axis < 0 ? "none" : std::string(1, "xyz"[first_axis]);
  // The last frame's balance between ranks: the slowest rank's render time over the mean.
  double t_render_sum = 0;
  for (const SubimageStats& s : run.subimages) t_render_sum += s.t_render;
  json["render_slowest_over_mean"] =
      t_render_sum > 0 ? t_render * static_cast<double>(run.subimages.size()) / t_render_sum : 1.0;
  // The last frame's: all ranks' samples over the slowest rank's time.
  json["samples_per_second"] = t_render > 0 ? samples_all / t_render : 0.0;
  json["brick_bytes_per_voxel"] = bytes_per_voxel;  // the largest over ranks
  json["subimages"] = sub;
  json["volume"] = {{"source", part.info.source},
                    {"dims", part.info.dims},
                    {"spacing", part.info.spacing},
                    {"origin", part.info.origin},
                    {"bounds", part.info.bounds()},
                    {"min", part.info.min_value},
                    {"max", part.info.max_value},
                    {"nan_voxels", part.info.nan_voxels},
                    {"infinite_voxels", part.info.infinite_voxels},
                    {"non_finite_treatment", "transparent"},
                    {"read", part.read.how},
                    {"stored_voxel_type", voxel_type_name(part.brick.voxels.stored_type())},
                    {"stored_bytes_per_voxel", part.brick.voxels.bytes_per_voxel()}};
  json["view"] = run.view;
  json["settings"] = run.settings;
  json["transfer_range"] = run.transfer_range;
  json["transfer_range_from"] = run.transfer_range_from;
  json["order"] = run.last_order;
  json["frames"] = frames["frames"];
  json["frame_summary"] = frames["frame_summary"];
  json["frame_summary"]["writer_niceness"] = run.writer_niceness;
  json["frame_summary"]["png_row_filter"] = kPngRowFilter;
  return json;
}

}  // namespace sortlast
