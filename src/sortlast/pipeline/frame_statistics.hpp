// The statistics of a run of frames: what each rank measured about its subimage, gathered to
// rank 0, each frame's times, and the JSON of `sortlast render --stats` (keys in the README).
#pragma once

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

#include "sortlast/comm/communicator.hpp"
#include "sortlast/composite/method.hpp"
#include "sortlast/composite/statistics.hpp"
#include "sortlast/image/image.hpp"
#include "sortlast/partition/brick.hpp"
#include "sortlast/render/raycast.hpp"

namespace sortlast {

// What each rank measured about its subimage, gathered to rank 0 for the statistics.
struct SubimageStats {
  double nonblank_fraction = 0;  // non-blank pixels / all pixels
  double rect_fraction = 0;      // bounding rectangle of the non-blank pixels / all pixels
  double rect_density = 0;       // non-blank pixels / bounding rectangle (0 when empty)
  double t_read = 0, t_partition = 0, t_render = 0;
  double rays = 0, samples = 0;
  double t_render_cpu = 0, t_prepare = 0, threads = 1, shaded = 0, skipped_empty = 0, skipped_terminated = 0,
         skipped_hull = 0;
  double brick_bytes = 0, brick_voxels = 0;
  double lanes = 0;           // SIMD lanes computed (RenderStats::lanes)
  double peak_rss_bytes = 0;  // this rank's peak resident memory at the end of the run
};

// What this rank measured about its subimage `rendered` of the bricks `part` and how it was
// rendered (peak_rss_bytes left 0).
SubimageStats subimage_stats(const Image<RGBA32>& rendered, const Partition& part, const RenderStats& rstats);

// Every rank's `mine` on rank 0 (rank order), empty elsewhere. Collective.
std::vector<SubimageStats> gather_subimage_stats(Communicator& comm, const SubimageStats& mine);

// What one frame took. t_render and t_frame (render and composite from a common start, as the
// library Renderer's stats) are each rank's own until the end of the run, then the largest over
// ranks; t_wall rank 0's, from the camera until the frame is handed to its output; summary the
// compositor's totals on rank 0 (of the last call when compositing is repeated), whose t_frame
// is the compositing wall time, written as the frame's t_composite.
struct FrameTimes {
  double azimuth = 0;
  // A series' frame: its step and file, the step's value range, the read's time on the slowest
  // rank, how long the frame waited for it, and whether it was read while the frame before ran.
  std::int64_t step = -1;
  std::string volume;
  float min_value = 0, max_value = 0;
  double t_read = 0, t_read_wait = 0;
  bool read_overlapped = false;
  double t_render = 0, t_frame = 0, t_wall = 0;
  // Rank 0's output of the frame: the frame-start barrier's wait and the error agreements'
  // (collectives), the display conversion before the hand-off, the hand-off's wait for room in
  // the writer's queue; on the writer thread the PNG's encoding (in memory) and the file's write
  // (with its sync), and the zlib level the PNG was compressed at (-1: no PNG).
  double t_barrier = 0, t_agree = 0, t_convert = 0, t_wait_writer = 0, t_encode = 0, t_write = 0;
  int png_level = -1;
  Summary summary;
};

// The statistics' "frames" (one entry per frame) and "frame_summary" (medians, frames per second)
// of frames `times`, the azimuth turning by `orbit`, the loop taking `t_loop` seconds.
nlohmann::json frames_json(const std::vector<FrameTimes>& times, double orbit, double t_loop);

// Everything the statistics of a run describe (on rank 0).
struct RunRecord {
  Method method;
  PixelFormat format{};
  std::int64_t width = 0, height = 0;
  const Partition* part = nullptr;
  std::vector<RankStats> last_all;       // the last frame's per-rank compositing statistics
  std::vector<Summary> runs;             // every compositing run
  std::vector<SubimageStats> subimages;  // every rank's subimage of the last frame
  std::vector<FrameTimes> times;         // every frame, t_render the largest over ranks
  std::vector<int> last_order;           // the last frame's visibility order
  nlohmann::json view;                   // the view's settings, as given
  nlohmann::json settings;               // every setting of the run's table, by name
  std::string renderer;                  // the ray caster chosen: "simd" or "scalar"
  double orbit = 0, t_loop = 0, t_read = 0;
  double t_composite = 0;                // one frame: its compositing wall time
  int writer_niceness = 0;               // rank 0's writer thread's nice value over the run's
  // The values the transfer function spans (--range, else the data's; a series' first step's),
  // and where they came from: "range", "data" or "first step".
  std::array<double, 2> transfer_range{0, 0};
  std::string transfer_range_from = "data";
};

// The statistics JSON of `sortlast render --stats` for `run`.
nlohmann::json render_statistics_json(const RunRecord& run);

}  // namespace sortlast
