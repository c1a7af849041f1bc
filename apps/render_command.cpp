// `sortlast render`: the whole sort-last pipeline of the paper's Figure 1, as a shell over the
// frame loop of pipeline/. In the partitioning phase every rank reads (or generates) only its own
// k-d brick; the frame loop ray-casts each rank's brick and composites the subimages in
// visibility order; this file keeps the options, rank 0's output files (PNG, .npy, statistics),
// the progress lines and bar and the movie. With --frames N the volume is read once, then each
// frame (the azimuth turned by --orbit degrees) is rendered and written as a numbered PNG and
// optionally a movie frame.
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <type_traits>

#include "command.hpp"
#include "sortlast/api/frame_settings.hpp"
#include "sortlast/api/settings_json.hpp"
#include "sortlast/base/clock.hpp"
#include "sortlast/composite/compositor.hpp"
#include "sortlast/io/atomic_file.hpp"
#include "sortlast/io/frame_paths.hpp"
#include "sortlast/io/frame_writer.hpp"
#include "sortlast/io/image_io.hpp"
#include "sortlast/io/movie.hpp"
#include "sortlast/io/npy.hpp"
#include "sortlast/io/png.hpp"
#include "sortlast/io/resident_memory.hpp"
#include "sortlast/io/stats_json.hpp"
#include "sortlast/partition/brick.hpp"
#include "sortlast/partition/read_partition.hpp"
#include "sortlast/partition/series_reader.hpp"
#include "sortlast/pipeline/frame_legend.hpp"
#include "sortlast/pipeline/frame_loop.hpp"
#include "sortlast/pipeline/frame_statistics.hpp"
#include "sortlast/render/camera.hpp"
#include "sortlast/render/pixel_convert.hpp"
#include "sortlast/render/raycast.hpp"
#include "sortlast/render/threads.hpp"
#include "sortlast/render/transfer_function.hpp"
#include "sortlast/volume/load.hpp"

namespace sortlast::app {
namespace {

struct RenderArgs : ViewChoice {
  SettingFlags settings;  // the rows of api::settings_table()
  std::string out = "sortlast.png";
  std::string npy, stats, data_dir, array;
  std::string raw_dims, raw_type, raw_endian = "little";
  std::vector<double> raw_spacing;
  bool quiet = false;
  bool strict = false;
  std::string save_subimages;
  int repeat = 1;
  std::int64_t frames = 1;
  double orbit = 0;
  bool orbit_given = false;  // else 360 / frames
  std::string movie;
  double movie_fps = 24;
  std::string steps;  // A:B[:S], a time series: --volume is a pattern numbered by these
};

// The settings of the run: the table's defaults, the given flags and the size. Throws api::Error
// naming the flag at fault.
api::RenderSettings settings_of(const RenderArgs& args) {
  api::RenderSettings s;
  args.settings.apply([&](const std::string& name, const std::string& text, const std::string& flag) {
    api::set_setting(s, name, text, flag);
  });
  s.width = s.height = args.size;
  return s;
}

class Progress {
 public:
  Progress(const Communicator& comm, bool quiet) : on_(comm.rank() == 0 && !quiet) {}
  template <class... A>
  void line(const char* format, A... args) const {
    if (!on_) return;
    std::printf("sortlast render: ");
    std::printf(format, args...);
    std::printf("\n");
    std::fflush(stdout);
  }

 private:
  bool on_;
};

std::optional<RawSpec> raw_spec(const RenderArgs& args) {
  if (args.raw_dims.empty() && args.raw_type.empty()) return std::nullopt;
  if (args.raw_dims.empty() || args.raw_type.empty())
    throw std::invalid_argument("a raw volume needs both --raw-dims and --raw-type");
  RawSpec raw;
  raw.dims = parse_dims(args.raw_dims);
  raw.type = parse_voxel_type(args.raw_type);
  if (args.raw_endian == "little") raw.endian = Endian::little;
  else if (args.raw_endian == "big") raw.endian = Endian::big;
  else throw std::invalid_argument("--raw-endian must be little or big");
  if (!args.raw_spacing.empty()) {
    if (args.raw_spacing.size() != 3) throw std::invalid_argument("--raw-spacing takes three numbers");
    raw.spacing = {args.raw_spacing[0], args.raw_spacing[1], args.raw_spacing[2]};
  }
  return raw;
}

// Whether what this process writes to stderr reaches a terminal: its stderr is one, or it is a
// pipe to mpirun (which passes every rank's stderr on) whose own stderr is one. Linux's /proc.
bool stderr_reaches_terminal() {
  if (::isatty(STDERR_FILENO) == 1) return true;
  struct stat mine {};
  if (::fstat(STDERR_FILENO, &mine) != 0 || !S_ISFIFO(mine.st_mode)) return false;
  std::error_code error;
  const std::string parent =
      std::filesystem::read_symlink("/proc/" + std::to_string(::getppid()) + "/fd/2", error).string();
  return !error && (parent.starts_with("/dev/pts/") || parent.starts_with("/dev/tty"));
}

// The progress of a run of many frames on rank 0's terminal: one line redrawn with \r, on stderr.
class FrameProgressBar {
 public:
  // Draws only when `on` and stderr reaches a terminal.
  FrameProgressBar(bool on, std::int64_t frames) : on_(on && stderr_reaches_terminal()), frames_(frames) {}
  // Shows `done` of the frames finished `seconds` after the first began.
  void update(std::int64_t done, double seconds) const {
    if (!on_) return;
    constexpr int kWidth = 30;
    const int filled = static_cast<int>(kWidth * done / frames_);
    std::fprintf(stderr, "\rframe %lld/%lld [%s%s] %.2f fps", static_cast<long long>(done),
                 static_cast<long long>(frames_), std::string(static_cast<std::size_t>(filled), '#').c_str(),
                 std::string(static_cast<std::size_t>(kWidth - filled), '.').c_str(),
                 seconds > 0 ? static_cast<double>(done) / seconds : 0.0);
    if (done == frames_) std::fprintf(stderr, "\n");
    std::fflush(stderr);
  }

 private:
  bool on_;
  std::int64_t frames_;
};

// What is decided once for all frames, before the volume is read.
struct FramePlan {
  api::RenderSettings settings;
  FrameSettings frame;  // of `settings`
  Method method;
  PixelFormat format{};
  FramePaths png, npy;  // the names of each frame's --out and --npy
  double orbit = 0;     // degrees of azimuth from one frame to the next
  std::int64_t frames = 1;
  // A time series: the step of each frame and the files' pattern (--steps; else empty).
  std::vector<std::int64_t> steps;
  FramePaths volumes;

  // The --volume of frame f: the series' file of its step, or --volume itself.
  std::string volume_of(std::int64_t f, const std::string& volume) const {
    return steps.empty() ? volume : volumes.path(steps[static_cast<std::size_t>(f)]);
  }
};

// The --volume request of frame f (its step's file, for a series).
VolumeRequest request_of(const RenderArgs& args, const FramePlan& plan, std::int64_t f, const std::optional<RawSpec>& raw) {
  return {plan.volume_of(f, args.volume), resolve_data_dir(args.data_dir, source_data_dir()), raw, args.array};
}

// The median over frames of what `field` reads from each.
template <class F>
double median_of(const std::vector<FrameTimes>& times, F field) {
  std::vector<double> values;
  for (const FrameTimes& t : times) values.push_back(field(t));
  return median(values);
}

// "a.png" for one file, "a_0000.png ... a_0035.png" for several.
std::string frame_range(const FramePaths& paths, std::int64_t frames) {
  if (frames == 1) return paths.path(0);
  return paths.path(0) + " ... " + paths.path(frames - 1);
}

// Rank 0's writer thread: two frames may wait, and the thread runs at a nice value 10 above the
// ranks', so that on cores that all render the PNG of frame i is encoded inside the render of
// frame i + 1 instead of preempting rank 0 when it is handed off (docs/options.md, t_wait_writer).
constexpr std::size_t kWriterQueueDepth = 2;
constexpr int kWriterNiceness = 10;

// The frames of one run, step by step: every rank renders and composites each frame (the azimuth
// turning by plan.orbit); rank 0 hands each to its writer thread, then the statistics are
// gathered and written. Every step is collective and returns "" or this rank's error, which the
// caller agrees on with any_rank_failed.
template <class P>
class FrameRun {
 public:
  FrameRun(Communicator& comm, const RenderArgs& args, const FramePlan& plan, SceneBricks& bricks,
           const std::optional<RawSpec>& raw, const Progress& progress)
      : comm_(comm), args_(args), plan_(plan), bricks_(bricks), raw_(raw), progress_(progress),
        bar_(comm.rank() == 0 && !args.quiet && plan.frames > 1, plan.frames) {
    run_.method = plan.method;
    run_.format = plan.format;
    run_.width = run_.height = args.size;
    run_.part = &bricks.partition();
    run_.times.resize(static_cast<std::size_t>(plan.frames));
  }

  // One frame loop for all frames: its renderer's tables and empty-space blocks are built once,
  // and frame 0's t_render includes that preparation. Rank 0's movie is started before the first
  // frame, so that a failing ffmpeg costs no rendering; its writer thread after the movie it
  // writes to (and so ended before it).
  bool start(const TransferFunction& tf) {
    tf_ = tf;
    std::string error = attempt([&] { loop_.emplace(comm_, bricks_, tf, plan_.frame); });
    if (comm_.rank() == 0 && plan_.settings.legend && error.empty())
      error = attempt([&] {
        legend_ = frame_legend(tf, transfer_range(plan_.settings.range, bricks_.info()),
                               legend_title(bricks_.info(), args_.array));
        (void)legend_layout(args_.size, args_.size, *legend_);  // the font, before any frame
      });
    // A series: the next step is read while this one renders.
    if (!plan_.steps.empty()) {
      series_ = std::make_unique<SeriesReader>(comm_, bricks_.partition());
      if (plan_.frames > 1) series_->prefetch(request_of(args_, plan_, 1, raw_));
    }
    if (comm_.rank() == 0 && !args_.movie.empty() && error.empty())
      error = attempt([&] { movie_ = std::make_unique<MovieWriter>(args_.movie, args_.size, args_.size, args_.movie_fps); });
    if (any_rank_failed(comm_, error)) return false;
    if (comm_.rank() == 0) {
      writer_.emplace(kWriterQueueDepth, kWriterNiceness);
      run_.writer_niceness = writer_->niceness();
    }
    loop_start_ = seconds_now();
    return true;
  }

  // Frame f: render, the subimages when asked, composite, hand the image to the writer.
  bool frame(std::int64_t f) {
    FrameTimes& t = run_.times[static_cast<std::size_t>(f)];
    if (series_ && !next_step(f, t)) return false;
    const double barrier_start = seconds_now();
    comm_.barrier();  // a common start, as the library Renderer's, so that t_frame means the same
    const double frame_start = seconds_now();
    t.t_barrier = frame_start - barrier_start;
    Subimage& sub = render(f, t);
    if (!args_.save_subimages.empty() && any_rank_failed(comm_, save_subimage(sub))) return false;
    // Before compositing, the ranks agree on whether rank 0 handed off and wrote the previous
    // frames: the one agreement of a frame (a failed hand-off is agreed on by the next frame or
    // by finish(), so that no collective waits for rank 0's hand-off).
    std::string error = handoff_error_;
    if (error.empty() && writer_) error = writer_->error();
    const double agree_start = seconds_now();
    if (any_rank_failed(comm_, error)) return false;
    t.t_agree = seconds_now() - agree_start;
    const CompositeFrame<P>& composited = composite(f, t);
    t.t_frame = seconds_now() - frame_start;
    if (comm_.rank() == 0) handoff_error_ = attempt([&] { hand_off(f, composited.image, t); });
    t.t_wall = seconds_now() - frame_start;
    bar_.update(f + 1, seconds_now() - loop_start_);
    return true;
  }

  // Waits for rank 0's files and movie, then gathers and writes the statistics.
  bool finish(double t_read) {
    std::string error = handoff_error_;
    if (writer_) {
      const std::string written = writer_->finish();
      if (error.empty()) error = written;
    }
    if (movie_ && error.empty()) error = attempt([&] { movie_->commit(); });
    run_.t_loop = seconds_now() - loop_start_;
    if (any_rank_failed(comm_, error)) return false;
    for (FrameTimes& t : run_.times) {
      t.t_render = comm_.max(t.t_render);
      t.t_frame = comm_.max(t.t_frame);
    }
    mine_.peak_rss_bytes = static_cast<double>(peak_resident_bytes());
    run_.subimages = gather_subimage_stats(comm_, mine_);
    report_memory();
    if (comm_.rank() == 0 && !args_.stats.empty()) error = attempt([&] { write_statistics(t_read); });
    return !any_rank_failed(comm_, error);
  }

  const RunRecord& record() const { return run_; }

 private:
  // A series: frame f's step in place of the last (read meanwhile, or now), the renderer's
  // tables made for it, and the step after it started. Collective.
  bool next_step(std::int64_t f, FrameTimes& t) {
    t.step = plan_.steps[static_cast<std::size_t>(f)];
    t.volume = plan_.volume_of(f, args_.volume);
    std::string error;
    if (f > 0) {
      error = attempt([&] {
        bricks_.next_step(series_->take(request_of(args_, plan_, f, raw_), t.t_read_wait, t.read_overlapped));
        loop_->prepare(tf_);
      });
      if (any_rank_failed(comm_, error)) return false;
      if (f + 1 < plan_.frames) series_->prefetch(request_of(args_, plan_, f + 1, raw_));
    }
    t.t_read = comm_.max(bricks_.partition().read_seconds);
    t.t_read_wait = comm_.max(t.t_read_wait);
    t.min_value = bricks_.info().min_value;
    t.max_value = bricks_.info().max_value;
    return true;
  }

  Subimage& render(std::int64_t f, FrameTimes& t) {
    t.azimuth = args_.azimuth + static_cast<double>(f) * plan_.orbit;
    Subimage& sub = loop_->render({t.azimuth, args_.elevation, args_.zoom, args_.perspective});
    t.t_render = sub.stats.seconds;
    if (f + 1 == plan_.frames) {
      mine_ = subimage_stats(sub.image, bricks_.partition(), sub.stats);
      run_.last_order = sub.order;
    }
    if (plan_.frames == 1) {
      const int threads = plan_.frame.rendering.threads;
      progress_.line("render: %lldx%lld %s in %.3f s (slowest rank, %d thread%s each)",
                     static_cast<long long>(args_.size), static_cast<long long>(args_.size),
                     std::string(format_name(plan_.format)).c_str(), comm_.max(sub.stats.seconds), threads,
                     threads == 1 ? "" : "s");
    }
    return sub;
  }

  // The subimages themselves, for compositing elsewhere: sub_<position>.npy, front to back.
  std::string save_subimage(const Subimage& sub) {
    const std::string error = attempt([&] {
      const std::vector<int>& order = sub.order;
      const std::size_t position =
          static_cast<std::size_t>(std::find(order.begin(), order.end(), comm_.rank()) - order.begin());
      char name[32];
      std::snprintf(name, sizeof name, "sub_%03zu.npy", position);
      write_npy(std::filesystem::path(args_.save_subimages) / name, npy_from_image(sub.image, NpyType::float32));
    });
    if (error.empty())
      progress_.line("wrote %d subimages (front to back) to %s", comm_.size(), args_.save_subimages.c_str());
    return error;
  }

  // One compositor for all frames and repetitions (each call starts with a barrier); the last
  // repetition hands the subimage over instead of copying it.
  const CompositeFrame<P>& composite(std::int64_t f, FrameTimes& t) {
    const CompositeFrame<P>* composited = nullptr;
    for (int i = 0; i < args_.repeat; ++i) {
      const double start = seconds_now();
      composited = &loop_->composite({}, i + 1 == args_.repeat);
      if (plan_.frames == 1) run_.t_composite = comm_.max(seconds_now() - start);
      run_.runs.push_back(composited->summary);
    }
    t.summary = composited->summary;
    if (f + 1 == plan_.frames) run_.last_all = composited->all;
    if (plan_.frames == 1)
      progress_.line("composite: %s over %d ranks in %.3f s", method_name(plan_.method).c_str(), comm_.size(),
                     run_.t_composite);
    return *composited;
  }

  // Rank 0: the frame over the background, converted for display and handed to the writer
  // thread, which compresses, writes and syncs the files while the next frame is rendered.
  void hand_off(std::int64_t f, std::span<const P> image, FrameTimes& t) {
    const double convert_start = seconds_now();
    std::vector<P> behind;
    if constexpr (!std::is_same_v<P, RGBAZ32>) {
      if (!plan_.settings.background.empty()) {
        RGBA32 b;
        for (int c = 0; c < 4; ++c) b.c[c] = static_cast<float>(plan_.settings.background[static_cast<std::size_t>(c)]);
        const P back = convert_pixel<P>(b);
        behind.resize(image.size());
        std::transform(image.begin(), image.end(), behind.begin(), [&](const P& p) { return over(p, back); });
        image = behind;
      }
    }
    std::vector<std::uint8_t> rgb;
    if (!args_.out.empty() || movie_) rgb = display_bytes(image, behind.empty());
    if (legend_ && !rgb.empty()) draw_legend_rgb8(rgb.data(), args_.size, args_.size, *legend_);
    std::optional<NpyArray> npy;
    if (!args_.npy.empty()) {
      Image<P> copy(args_.size, args_.size);
      std::copy(image.begin(), image.end(), copy.data());
      npy = npy_from_image(copy, plan_.format == PixelFormat::ga64 ? NpyType::float64 : NpyType::float32);
    }
    const std::string png_path = args_.out.empty() ? "" : plan_.png.path(f);
    const std::string npy_path = args_.npy.empty() ? "" : plan_.npy.path(f);
    const double submit_start = seconds_now();
    t.t_convert = submit_start - convert_start;
    // The job fills in its own frame's times (nothing else touches them until finish()).
    writer_->submit([rgb = std::move(rgb), npy = std::move(npy), png_path, npy_path, side = args_.size,
                     movie = movie_.get(), &t] {
      if (!png_path.empty()) {
        const double encode_start = seconds_now();
        std::vector<std::uint8_t> png;
        try {
          png = encode_png(side, side, 3, rgb.data());
        } catch (const std::exception& e) {
          throw std::runtime_error(png_path + ": " + e.what());
        }
        const double write_start = seconds_now();
        write_file_atomically(png_path, std::as_bytes(std::span(png)));
        t.t_encode = write_start - encode_start;
        t.t_write = seconds_now() - write_start;
        t.png_level = kPngZlibLevel;
      }
      if (npy) write_npy(npy_path, *npy);
      if (movie) movie->add_frame(rgb);
    });
    t.t_wait_writer = seconds_now() - submit_start;
  }

  // The display bytes of the composited `image` (over black): when `blank_outside` (no
  // background was laid under it), only the rows and columns of the frame's non-blank rectangle
  // are converted; outside it, every pixel is blank, whose bytes are 0.
  std::vector<std::uint8_t> display_bytes(std::span<const P> image, bool blank_outside) const {
    const std::int64_t side = args_.size;
    Rect rect{0, 0, side, side};
    if constexpr (!std::is_same_v<P, RGBAZ32>)  // a blank depth pixel may have colour
      if (blank_outside) rect = intersect(loop_->final_nonblank(), rect);
    if (rect.area() == side * side) return display_rgb(image);
    std::vector<std::uint8_t> rgb(static_cast<std::size_t>(side * side * 3), 0);
    const std::span<std::uint8_t> bytes(rgb);
    for (std::int64_t y = rect.y0; y < rect.y1; ++y) {
      const auto first = static_cast<std::size_t>(y * side + rect.x0), count = static_cast<std::size_t>(rect.width());
      display_rgb_into(image.subspan(first, count), bytes.subspan(first * 3, count * 3));
    }
    return rgb;
  }

  void report_memory() const {
    const std::vector<SubimageStats>& subimages = run_.subimages;
    if (subimages.empty()) return;
    const auto [lo, hi] = std::minmax_element(subimages.begin(), subimages.end(), [](const auto& a, const auto& b) {
      return a.peak_rss_bytes < b.peak_rss_bytes;
    });
    progress_.line("memory: peak RSS %.1f MiB on rank 0, max %.1f MiB (rank %d), min %.1f MiB (rank %d)",
                   subimages[0].peak_rss_bytes / 1048576.0, hi->peak_rss_bytes / 1048576.0,
                   static_cast<int>(hi - subimages.begin()), lo->peak_rss_bytes / 1048576.0,
                   static_cast<int>(lo - subimages.begin()));
  }

  void write_statistics(double t_read) {
    run_.view = {{"transfer", args_.transfer}, {"azimuth", args_.azimuth}, {"elevation", args_.elevation},
                 {"zoom", args_.zoom}, {"perspective", args_.perspective}};
    run_.settings = api::settings_json(plan_.settings);
    run_.orbit = plan_.orbit;
    run_.t_read = t_read;
    run_.renderer = plan_.settings.renderer;
    run_.transfer_range = plan_.frame.rendering.value_range.value_or(
        transfer_range(plan_.settings.range, bricks_.info()));
    run_.transfer_range_from = plan_.settings.range.size() == 2 ? "range" : plan_.steps.empty() ? "data" : "first step";
    const std::string text = render_statistics_json(run_).dump(2) + "\n";
    write_file_atomically(args_.stats, std::as_bytes(std::span(text)));
  }

  Communicator& comm_;
  const RenderArgs& args_;
  const FramePlan& plan_;
  SceneBricks& bricks_;
  const std::optional<RawSpec>& raw_;
  const Progress& progress_;
  const FrameProgressBar bar_;
  std::optional<FrameLoop<P>> loop_;
  TransferFunction tf_;
  std::optional<LegendSpec> legend_;      // rank 0, with --legend
  std::unique_ptr<SeriesReader> series_;  // a series' steps after the first
  std::unique_ptr<MovieWriter> movie_;
  std::optional<FrameWriter> writer_;
  std::string handoff_error_;  // rank 0's failure to hand a frame off, agreed on with the next
  RunRecord run_;
  SubimageStats mine_;  // this rank's subimage of the last frame
  double loop_start_ = 0;
};

// Renders, composites and writes every frame, then the statistics. Collective; returns the exit
// code, the same on every rank.
template <class P>
int render_frames(Communicator& comm, const RenderArgs& args, const FramePlan& plan, SceneBricks& bricks,
                  const std::optional<RawSpec>& raw, const TransferFunction& tf, double t_read,
                  const Progress& progress) {
  FrameRun<P> frames(comm, args, plan, bricks, raw, progress);
  if (!frames.start(tf)) return 1;
  for (std::int64_t f = 0; f < plan.frames; ++f)
    if (!frames.frame(f)) return 1;
  if (!frames.finish(t_read)) return 1;
  const RunRecord& run = frames.record();
  if (plan.frames > 1)
    progress.line("%lld frames in %.3f s, %.2f frames per second (median render %.3f s, composite %.3f s)",
                  static_cast<long long>(plan.frames), run.t_loop, static_cast<double>(plan.frames) / run.t_loop,
                  median_of(run.times, [](const FrameTimes& t) { return t.t_render; }),
                  median_of(run.times, [](const FrameTimes& t) { return t.summary.t_frame; }));
  if (!args.out.empty()) progress.line("wrote %s", frame_range(plan.png, plan.frames).c_str());
  if (!args.npy.empty()) progress.line("wrote %s", frame_range(plan.npy, plan.frames).c_str());
  if (!args.movie.empty()) progress.line("wrote %s", args.movie.c_str());
  if (!args.stats.empty()) progress.line("wrote %s", args.stats.c_str());
  return 0;
}

// The plan of the run (settings, method, format, file names, orbit) after every check that the
// ranks make alike. Throws naming the option at fault.
FramePlan plan_of(Communicator& comm, const RenderArgs& args) {
  FramePlan plan;
  plan.settings = settings_of(args);
  plan.frame = api::frame_settings_of(plan.settings);
  plan.method = plan.frame.compositing.method;
  plan.format = parse_format(plan.settings.format);
  if (plan.settings.rounding != "nearest")
    throw std::invalid_argument("--rounding " + plan.settings.rounding + " is for sortlast composite and the APIs");
  if (plan.settings.background.size() != 0 && plan.settings.background.size() != 4)
    throw std::invalid_argument("--background takes 4 values (premultiplied r, g, b, opacity), not " +
                                std::to_string(plan.settings.background.size()));
  // The compositor's own checks of the process count and options, before any work.
  plan_for(plan.frame.compositing, comm.size(), comm.rank(), args.size, args.size, plan.format);
  if (args.size < 1 || args.size > 16384) throw std::invalid_argument("--size must be in 1..16384");
  if (!(args.zoom > 0)) throw std::invalid_argument("--zoom must be positive");
  if (args.frames < 1 || args.frames > 1000000)
    throw std::invalid_argument("--frames must be in 1..1000000, not " + std::to_string(args.frames));
  plan.frames = args.frames;
  if (!args.steps.empty()) {
    if (args.frames != 1) throw std::invalid_argument("--steps renders one frame per step: leave --frames out");
    plan.steps = parse_steps(args.steps);
    plan.frames = static_cast<std::int64_t>(plan.steps.size());
    plan.volumes = FramePaths(args.volume, 1, "--volume");
    if (!plan.volumes.numbered())
      throw std::invalid_argument("--volume " + args.volume +
                                  ": --steps needs a file pattern with one integer conversion, such as run/step_%04d.vti");
  }
  if (!std::isfinite(args.azimuth)) throw std::invalid_argument("--azimuth must be a finite number of degrees");
  if (args.orbit_given && !std::isfinite(args.orbit))
    throw std::invalid_argument("--orbit must be a finite number of degrees per frame");
  // A series stands still unless --orbit turns it; an orbit of frames turns once.
  plan.orbit = args.orbit_given ? args.orbit : plan.steps.empty() ? 360.0 / static_cast<double>(plan.frames) : 0.0;
  if (plan.frames > 1 && args.repeat > 1) throw std::invalid_argument("--repeat needs --frames 1 (and no --steps)");
  if (plan.frames > 1 && !args.save_subimages.empty())
    throw std::invalid_argument("--save-subimages needs --frames 1 (and no --steps)");
  if (!(args.movie_fps > 0) || args.movie_fps > 1000) throw std::invalid_argument("--movie-fps must be in (0, 1000]");
  if (!args.out.empty()) plan.png = FramePaths(args.out, plan.frames, "--out");
  if (!args.npy.empty()) plan.npy = FramePaths(args.npy, plan.frames, "--npy");
  return plan;
}

// Rank 0's checks of the files it will write: "" or the first problem.
std::string check_output_files(const RenderArgs& args, const FramePlan& plan) {
  std::string error;
  const std::string first_png = args.out.empty() ? "" : plan.png.path(0);
  const std::string first_npy = args.npy.empty() ? "" : plan.npy.path(0);
  for (const auto& [path, option] : {std::pair{first_png, "--out"}, {first_npy, "--npy"}, {args.stats, "--stats"},
                                     {args.movie, "--movie"}})
    if (error.empty()) error = check_output_folder(path, option);
  if (error.empty() && !args.movie.empty())
    if (const std::string missing = attempt([] { (void)find_ffmpeg(); }); !missing.empty())
      error = "--movie " + args.movie + ": " + missing;
  if (error.empty() && !args.save_subimages.empty() && !std::filesystem::is_directory(args.save_subimages))
    error = "--save-subimages " + args.save_subimages + ": not a folder";
  return error;
}

// The transfer function of --transfer, read on rank 0 and broadcast; false on every rank when
// `error` (this rank's so far) or the reading failed on any rank.
bool read_transfer(Communicator& comm, const RenderArgs& args, std::string error, TransferFunction& tf) {
  Bytes tf_text;
  if (error.empty() && comm.rank() == 0) {
    error = attempt([&] {
      const std::string text = transfer_function_text(args.transfer);
      tf = parse_transfer_function(text, "--transfer " + args.transfer);
      tf_text.resize(text.size());
      std::memcpy(tf_text.data(), text.data(), text.size());
    });
  }
  if (any_rank_failed(comm, error)) return false;
  comm.broadcast(tf_text, 0);
  if (comm.rank() != 0)
    tf = parse_transfer_function(std::string_view(reinterpret_cast<const char*>(tf_text.data()), tf_text.size()),
                                 "--transfer " + args.transfer);
  return true;
}

// The partitioning phase: every rank reads its own brick, cut (with split "views") on the planes
// this run's rays cross least; the views repeat after a whole turn of azimuth, so one turn's
// frames stand for them all. Throws naming the problem.
Partition read_bricks(Communicator& comm, const RenderArgs& args, const FramePlan& plan, const std::optional<RawSpec>& raw) {
  const double turn = plan.orbit == 0 ? 1.0 : std::ceil(360.0 / std::fabs(plan.orbit)) + 1.0;
  const std::int64_t distinct = turn < static_cast<double>(plan.frames) ? static_cast<std::int64_t>(turn) : plan.frames;
  std::vector<ViewSpec> views;
  for (std::int64_t f = 0; f < distinct; ++f)
    views.push_back({args.azimuth + static_cast<double>(f) * plan.orbit, args.elevation, args.zoom, args.perspective});
  ReadOptions read_options;
  if (plan.settings.split == "views") read_options.rays_along = rays_along(views);
  Partition part = read_partition(comm, request_of(args, plan, 0, raw), read_options);
  const std::int64_t non_finite = part.info.nan_voxels + part.info.infinite_voxels;
  if (args.strict && non_finite > 0)
    throw std::runtime_error(part.info.source + ": " + std::to_string(part.info.nan_voxels) + " NaN and " +
                             std::to_string(part.info.infinite_voxels) + " infinite voxels (refused by --strict)");
  return part;
}

// The progress lines of the partitioning phase. Collective (reductions).
void report_bricks(Communicator& comm, const Partition& part, double t_read, const Progress& progress) {
  const std::int64_t most_voxels = comm.max(part.brick.voxel_count()), fewest_voxels = comm.min(part.brick.voxel_count());
  const double t_partition = comm.max(part.seconds);
  progress.line("read %s: %s voxels, spacing %g %g %g, values %g..%g, %lld NaN and %lld infinite voxels "
                "(rendered transparent), in %.3f s",
                part.info.source.c_str(), dims_string(part.info.dims).c_str(), part.info.spacing[0],
                part.info.spacing[1], part.info.spacing[2], static_cast<double>(part.info.min_value),
                static_cast<double>(part.info.max_value), static_cast<long long>(part.info.nan_voxels),
                static_cast<long long>(part.info.infinite_voxels), t_read);
  progress.line("partition: %d k-d bricks (%s), %lld..%lld voxels per brick with ghosts, kept as %s (%zu B a voxel), "
                "in %.3f s",
                comm.size(), part.read.how.c_str(), static_cast<long long>(fewest_voxels),
                static_cast<long long>(most_voxels), std::string(voxel_type_name(part.brick.voxels.stored_type())).c_str(),
                part.brick.voxels.bytes_per_voxel(), t_partition);
}

int run(Communicator& comm, const RenderArgs& args) {
  const Progress progress(comm, args.quiet);
  // Checks every rank makes alike (so they agree), then rank 0's checks of its files.
  FramePlan plan;
  std::optional<RawSpec> raw;
  std::string error = attempt([&] {
    plan = plan_of(comm, args);
    raw = raw_spec(args);
  });
  if (error.empty() && comm.rank() == 0) error = check_output_files(args, plan);
  TransferFunction tf;
  if (!read_transfer(comm, args, error, tf)) return 1;

  Partition part;
  if (any_rank_failed(comm, attempt([&] { part = read_bricks(comm, args, plan, raw); }))) return 1;
  const double t_read = comm.max(part.read_seconds);
  report_bricks(comm, part, t_read, progress);

  // Rendering phase, then compositing and output, for every frame.
  const VolumeFrame frame{part.info.dims, part.info.spacing};
  error = attempt([&] {
    (void)make_camera({args.azimuth, args.elevation, args.zoom, args.perspective}, frame, args.size, args.size);
  });
  if (any_rank_failed(comm, error)) return 1;
  if (args.settings.given("threads"))
    warn_if_threads_exceed_cores(comm, plan.frame.rendering.threads, "sortlast render");
  // What depends on the volume: the clip planes in its voxels, and a series' range (the first step's).
  plan.frame.rendering.clip_planes = api::voxel_clip_planes(plan.settings, part.info);
  if (!plan.steps.empty() && !plan.frame.rendering.value_range)
    plan.frame.rendering.value_range = transfer_range(plan.settings.range, part.info);
  SceneBricks bricks(std::move(part));
  return visit_format(plan.format, [&](auto pixel) {
    return render_frames<decltype(pixel)>(comm, args, plan, bricks, raw, tf, t_read, progress);
  });
}

}  // namespace

void add_render_command(CLI::App& app, CommandRunner& runner) {
  auto args = std::make_shared<RenderArgs>();
  CLI::App* sub = app.add_subcommand("render", "sort-last parallel volume rendering: partition, ray-cast, composite");
  add_view_options(sub, *args);
  const api::RenderSettings defaults;
  args->settings.add(sub, api::settings_table(), [defaults](std::string_view name) { return api::setting_text(defaults, name); },
                     {"shading"});
  sub->add_option("--out", args->out, "final image as PNG (over black); empty for none")->capture_default_str();
  sub->add_option("--npy", args->npy, "also write the final image as .npy (H, W, channels)");
  sub->add_option("--stats", args->stats, "write statistics as JSON");
  sub->add_option("--data-dir", args->data_dir, "folder of the named volumes (else $SORTLAST_DATA, else the source tree's data/)");
  sub->add_option("--array", args->array, "the point data array of a .vti --volume (default: its active scalars, else its first)");
  sub->add_option("--raw-dims", args->raw_dims, "dimensions XxYxZ of a raw --volume file");
  sub->add_option("--raw-type", args->raw_type, "voxel type of a raw --volume file: uint8 int8 uint16 int16 uint32 int32 float32 float64");
  sub->add_option("--raw-endian", args->raw_endian, "byte order of a raw --volume file: little or big")->capture_default_str();
  sub->add_option("--raw-spacing", args->raw_spacing, "voxel spacing of a raw --volume file (three numbers)")->expected(3);
  sub->add_option("--save-subimages", args->save_subimages,
                  "also write every rank's subimage (float32 RGBA) as FOLDER/sub_NNN.npy, numbered front to back");
  sub->add_option("--repeat", args->repeat, "composite the same subimages this many times; times are medians")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  sub->add_option("--frames", args->frames,
                  "render this many frames, the azimuth turning by --orbit degrees from each to the next; --out "
                  "and --npy take a pattern such as orbit/frame_%04d.png, else get _0000, _0001, ... before "
                  "the extension")
      ->capture_default_str();
  CLI::Option* orbit = sub->add_option("--orbit", args->orbit, "degrees of azimuth per frame (default 360 / --frames)");
  sub->add_option("--movie", args->movie, "also write the frames as an H.264 MP4 movie through ffmpeg (from PATH, or $SORTLAST_FFMPEG)");
  sub->add_option("--movie-fps", args->movie_fps, "frames per second of the --movie")->capture_default_str();
  sub->add_option("--steps", args->steps,
                  "A:B[:S]: a time series, one frame per step A, A+S, ... B, each read from --volume as a pattern "
                  "such as run/step_%04d.vti (every rank reads its brick of each file, the next one while the "
                  "current frame renders)");
  sub->add_flag("--quiet", args->quiet, "no progress lines, no progress bar");
  sub->add_flag("--strict", args->strict, "refuse a volume with NaN or infinite voxels (else they are transparent)");
  sub->callback([args, sub, orbit, &runner] {
    args->orbit_given = orbit->count() > 0;
    runner = [args](Communicator& comm) { return run(comm, *args); };
  });
}

}  // namespace sortlast::app
