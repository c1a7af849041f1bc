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
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <type_traits>

#include "command.hpp"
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

struct RenderArgs : CompositingChoice, ViewChoice {
  std::string format = "rgba32";
  double step = 0.5;
  double termination = 0.999;  // RenderOptions::termination
  std::string renderer = "simd";
  bool compact_memory = false;
  std::string split = "views";  // how the k-d tree picks its axes: views or longest
  std::string out = "sortlast.png";
  std::string npy, stats, data_dir;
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
  int threads = 0;  // when not given: default_render_threads
  bool threads_given = false;
};

double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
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
  Method method;
  PixelFormat format{};
  CompositeOptions options;
  FramePaths png, npy;  // the names of each frame's --out and --npy
  double orbit = 0;     // degrees of azimuth from one frame to the next
};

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

// Renders, composites and writes every frame (the azimuth turning by plan.orbit), then the
// statistics. Collective; returns the exit code, the same on every rank.
template <class P>
int render_frames(Communicator& comm, const RenderArgs& args, const FramePlan& plan, const SceneBricks& bricks,
                  const TransferFunction& tf, const RenderOptions& render_options, double t_read,
                  const Progress& progress) {
  const bool one_frame = args.frames == 1;
  const std::int64_t width = args.size, height = args.size;
  const Partition& part = bricks.partition();
  // One frame loop for all frames: its renderer's tables and empty-space blocks are built once,
  // and frame 0's t_render includes that preparation (as render_brick's does). Rank 0's movie is
  // started before the first frame, so that a failing ffmpeg costs no rendering.
  std::optional<FrameLoop<P>> loop;
  std::unique_ptr<MovieWriter> movie;
  std::string error = attempt([&] { loop.emplace(comm, bricks, tf, FrameSettings{width, height, plan.options, render_options}); });
  if (comm.rank() == 0 && !args.movie.empty() && error.empty())
    error = attempt([&] { movie = std::make_unique<MovieWriter>(args.movie, width, height, args.movie_fps); });
  if (any_rank_failed(comm, error)) return 1;
  // Rank 0's writer thread, made after the movie it writes to (and so ended before it).
  std::optional<FrameWriter> writer;
  if (comm.rank() == 0) writer.emplace();

  const FrameProgressBar bar(comm.rank() == 0 && !args.quiet && !one_frame, args.frames);
  RunRecord run;
  run.method = plan.method;
  run.format = plan.format;
  run.width = width;
  run.height = height;
  run.part = &part;
  run.times.resize(static_cast<std::size_t>(args.frames));
  SubimageStats mine;  // this rank's subimage of the last frame
  const double loop_start = now();
  for (std::int64_t f = 0; f < args.frames; ++f) {
    FrameTimes& t = run.times[static_cast<std::size_t>(f)];
    // A common start, as the library Renderer's, so that t_frame means the same in both.
    comm.barrier();
    const double frame_start = now();
    t.azimuth = args.azimuth + static_cast<double>(f) * plan.orbit;
    Subimage& sub = loop->render({t.azimuth, args.elevation, args.zoom, args.perspective});
    const std::vector<int>& order = sub.order;
    t.t_render = sub.stats.seconds;
    if (f + 1 == args.frames) {
      mine = subimage_stats(sub.image, part, sub.stats);
      run.last_order = order;
    }
    if (one_frame) {
      const double t_render = comm.max(sub.stats.seconds);
      progress.line("render: %lldx%lld %s in %.3f s (slowest rank, %d thread%s each)", static_cast<long long>(width),
                    static_cast<long long>(height), std::string(format_name(plan.format)).c_str(), t_render,
                    render_options.threads, render_options.threads == 1 ? "" : "s");
    }

    // The subimages themselves, for compositing elsewhere: sub_<position>.npy, front to back.
    if (!args.save_subimages.empty()) {
      error = attempt([&] {
        const std::size_t position =
            static_cast<std::size_t>(std::find(order.begin(), order.end(), comm.rank()) - order.begin());
        char name[32];
        std::snprintf(name, sizeof name, "sub_%03zu.npy", position);
        write_npy(std::filesystem::path(args.save_subimages) / name, npy_from_image(sub.image, NpyType::float32));
      });
      if (any_rank_failed(comm, error)) return 1;
      progress.line("wrote %d subimages (front to back) to %s", comm.size(), args.save_subimages.c_str());
    }

    // Compositing phase, with one compositor for all frames and repetitions (each call starts
    // with a barrier). Before it the ranks agree on whether rank 0 wrote the previous frames.
    if (writer && error.empty()) error = writer->error();
    if (any_rank_failed(comm, error)) return 1;
    const CompositeFrame<P>* composited = nullptr;
    for (int i = 0; i < args.repeat; ++i) {
      const double start = now();
      // The last repetition hands the subimage over instead of copying it.
      composited = &loop->composite({}, i + 1 == args.repeat);
      if (one_frame) run.t_composite = comm.max(now() - start);
      run.runs.push_back(composited->summary);
    }
    t.summary = composited->summary;
    t.t_frame = now() - frame_start;
    if (f + 1 == args.frames) run.last_all = composited->all;
    if (one_frame)
      progress.line("composite: %s over %d ranks in %.3f s", method_name(plan.method).c_str(), comm.size(),
                    run.t_composite);

    // Output of the frame: rank 0 converts it for display and hands it to its writer thread,
    // which compresses, writes and syncs the files while the next frame is rendered.
    if (comm.rank() == 0 && error.empty())
      error = attempt([&] {
        const std::span<const P> image = composited->image;
        std::vector<std::uint8_t> rgb;
        if (!args.out.empty() || movie) rgb = display_rgb(image);
        std::optional<NpyArray> npy;
        if (!args.npy.empty()) {
          Image<P> copy(width, height);
          std::copy(image.begin(), image.end(), copy.data());
          npy = npy_from_image(copy, plan.format == PixelFormat::ga64 ? NpyType::float64 : NpyType::float32);
        }
        const std::string png_path = args.out.empty() ? "" : plan.png.path(f);
        const std::string npy_path = args.npy.empty() ? "" : plan.npy.path(f);
        writer->submit([rgb = std::move(rgb), npy = std::move(npy), png_path, npy_path, width, height,
                        movie = movie.get()] {
          if (!png_path.empty()) write_png(png_path, width, height, 3, rgb.data());
          if (npy) write_npy(npy_path, *npy);
          if (movie) movie->add_frame(rgb);
        });
      });
    t.t_wall = now() - frame_start;
    bar.update(f + 1, now() - loop_start);
  }
  if (writer && error.empty()) error = writer->finish();
  if (movie && error.empty()) error = attempt([&] { movie->commit(); });
  const double t_loop = now() - loop_start;
  if (any_rank_failed(comm, error)) return 1;

  // Statistics: every frame's times as the largest over ranks, the last frame's subimages.
  for (FrameTimes& t : run.times) {
    t.t_render = comm.max(t.t_render);
    t.t_frame = comm.max(t.t_frame);
  }
  mine.peak_rss_bytes = static_cast<double>(peak_resident_bytes());
  run.subimages = gather_subimage_stats(comm, mine);
  const std::vector<SubimageStats>& subimages = run.subimages;
  if (!subimages.empty()) {
    const auto [lo, hi] = std::minmax_element(subimages.begin(), subimages.end(), [](const auto& a, const auto& b) {
      return a.peak_rss_bytes < b.peak_rss_bytes;
    });
    progress.line("memory: peak RSS %.1f MiB on rank 0, max %.1f MiB (rank %d), min %.1f MiB (rank %d)",
                  subimages[0].peak_rss_bytes / 1048576.0, hi->peak_rss_bytes / 1048576.0,
                  static_cast<int>(hi - subimages.begin()), lo->peak_rss_bytes / 1048576.0,
                  static_cast<int>(lo - subimages.begin()));
  }
  if (comm.rank() == 0 && !args.stats.empty())
    error = attempt([&] {
      run.view = {{"transfer", args.transfer}, {"azimuth", args.azimuth}, {"elevation", args.elevation},
                  {"zoom", args.zoom}, {"perspective", args.perspective}, {"step", args.step},
                  {"termination", args.termination}};
      run.orbit = plan.orbit;
      run.t_loop = t_loop;
      run.t_read = t_read;
      run.renderer = args.renderer;
      const std::string text = render_statistics_json(run).dump(2) + "\n";
      write_file_atomically(args.stats, std::as_bytes(std::span(text)));
    });
  if (any_rank_failed(comm, error)) return 1;
  if (!one_frame)
    progress.line("%lld frames in %.3f s, %.2f frames per second (median render %.3f s, composite %.3f s)",
                  static_cast<long long>(args.frames), t_loop, static_cast<double>(args.frames) / t_loop,
                  median_of(run.times, [](const FrameTimes& t) { return t.t_render; }),
                  median_of(run.times, [](const FrameTimes& t) { return t.summary.t_frame; }));
  if (!args.out.empty()) progress.line("wrote %s", frame_range(plan.png, args.frames).c_str());
  if (!args.npy.empty()) progress.line("wrote %s", frame_range(plan.npy, args.frames).c_str());
  if (!args.movie.empty()) progress.line("wrote %s", args.movie.c_str());
  if (!args.stats.empty()) progress.line("wrote %s", args.stats.c_str());
  return 0;
}

int run(Communicator& comm, const RenderArgs& args) {
  const Progress progress(comm, args.quiet);
  // Checks every rank makes alike (so they agree), then rank 0's checks of its files.
  Method method;
  PixelFormat format{};
  CompositeOptions options;
  std::optional<RawSpec> raw;
  FramePaths png_paths, npy_paths;
  double orbit = 0;
  std::string error = attempt([&] {
    method = parse_method(args.method);
    format = parse_format(args.format);
    check_operator(Operator::over, format);  // volume rendering composites with over only
    options = CompositeOptions{method, {}, parse_remainder(args.remainder), args.radix, parse_wire_format(args.wire)};
    options.parts = parse_part_choice(args.parts);
    // The compositor's own checks of the process count and options, before any work.
    plan_for(options, comm.size(), comm.rank(), args.size, args.size, format);
    if (args.size < 1 || args.size > 16384) throw std::invalid_argument("--size must be in 1..16384");
    if (!(args.zoom > 0)) throw std::invalid_argument("--zoom must be positive");
    if (!(args.step > 0) || args.step > 100) throw std::invalid_argument("--step must be in (0, 100]");
    if (!(args.termination > 0) || args.termination > 1)
      throw std::invalid_argument("--termination must be in (0, 1]");
    if (args.threads_given && (args.threads < 1 || args.threads > kMaxRenderThreads))
      throw std::invalid_argument("--threads must be in 1.." + std::to_string(kMaxRenderThreads) + ", not " +
                                  std::to_string(args.threads));
    raw = raw_spec(args);
    (void)parse_renderer(args.renderer);
    if (args.split != "views" && args.split != "longest")
      throw std::invalid_argument("--split must be views or longest, not " + args.split);
    if (args.frames < 1 || args.frames > 1000000)
      throw std::invalid_argument("--frames must be in 1..1000000, not " + std::to_string(args.frames));
    if (!std::isfinite(args.azimuth)) throw std::invalid_argument("--azimuth must be a finite number of degrees");
    if (args.orbit_given && !std::isfinite(args.orbit))
      throw std::invalid_argument("--orbit must be a finite number of degrees per frame");
    orbit = args.orbit_given ? args.orbit : 360.0 / static_cast<double>(args.frames);
    if (args.frames > 1 && args.repeat > 1) throw std::invalid_argument("--repeat needs --frames 1");
    if (args.frames > 1 && !args.save_subimages.empty()) throw std::invalid_argument("--save-subimages needs --frames 1");
    if (!(args.movie_fps > 0) || args.movie_fps > 1000) throw std::invalid_argument("--movie-fps must be in (0, 1000]");
    if (!args.out.empty()) png_paths = FramePaths(args.out, args.frames, "--out");
    if (!args.npy.empty()) npy_paths = FramePaths(args.npy, args.frames, "--npy");
  });
  if (error.empty() && comm.rank() == 0) {
    const std::string first_png = args.out.empty() ? "" : png_paths.path(0);
    const std::string first_npy = args.npy.empty() ? "" : npy_paths.path(0);
    for (const auto& [path, option] : {std::pair{first_png, "--out"}, {first_npy, "--npy"}, {args.stats, "--stats"},
                                       {args.movie, "--movie"}})
      if (error.empty()) error = check_output_folder(path, option);
    if (error.empty() && !args.movie.empty())
      if (const std::string missing = attempt([] { (void)find_ffmpeg(); }); !missing.empty())
        error = "--movie " + args.movie + ": " + missing;
    if (error.empty() && !args.save_subimages.empty() && !std::filesystem::is_directory(args.save_subimages))
      error = "--save-subimages " + args.save_subimages + ": not a folder";
  }
  Bytes tf_text;
  TransferFunction tf;
  if (error.empty() && comm.rank() == 0) {
    error = attempt([&] {
      const std::string text = transfer_function_text(args.transfer);
      tf = parse_transfer_function(text, "--transfer " + args.transfer);
      tf_text.resize(text.size());
      std::memcpy(tf_text.data(), text.data(), text.size());
    });
  }
  if (any_rank_failed(comm, error)) return 1;
  comm.broadcast(tf_text, 0);
  if (comm.rank() != 0)
    tf = parse_transfer_function(std::string_view(reinterpret_cast<const char*>(tf_text.data()), tf_text.size()),
                                 "--transfer " + args.transfer);

  // Partitioning phase: every rank reads its own brick; whole-volume facts are reduced.
  Partition part;
  error = attempt([&] {
    // The k-d tree cuts the planes this run's rays cross least (an orbit about z: the z axis).
    // The views repeat after a whole turn of azimuth, so one turn's frames stand for them all.
    const double turn = orbit == 0 ? 1.0 : std::ceil(360.0 / std::fabs(orbit)) + 1.0;
    const std::int64_t distinct = turn < static_cast<double>(args.frames) ? static_cast<std::int64_t>(turn) : args.frames;
    std::vector<ViewSpec> views;
    for (std::int64_t f = 0; f < distinct; ++f)
      views.push_back({args.azimuth + static_cast<double>(f) * orbit, args.elevation, args.zoom, args.perspective});
    ReadOptions read_options;
    if (args.split == "views") read_options.rays_along = rays_along(views);
    part = read_partition(comm, {args.volume, resolve_data_dir(args.data_dir, source_data_dir()), raw}, read_options);
    const std::int64_t non_finite = part.info.nan_voxels + part.info.infinite_voxels;
    if (args.strict && non_finite > 0)
      throw std::runtime_error(part.info.source + ": " + std::to_string(part.info.nan_voxels) + " NaN and " +
                               std::to_string(part.info.infinite_voxels) + " infinite voxels (refused by --strict)");
  });
  if (any_rank_failed(comm, error)) return 1;
  const double t_read = comm.max(part.read_seconds);
  const std::int64_t most_voxels = comm.max(part.brick.voxel_count()), fewest_voxels = comm.min(part.brick.voxel_count());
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
                part.brick.voxels.bytes_per_voxel(), comm.max(part.seconds));

  // Rendering phase, then compositing and output, for every frame.
  const VolumeFrame frame{part.info.dims, part.info.spacing};
  error = attempt([&] {
    (void)make_camera({args.azimuth, args.elevation, args.zoom, args.perspective}, frame, args.size, args.size);
  });
  if (any_rank_failed(comm, error)) return 1;
  RenderOptions render_options;
  render_options.step = args.step;
  render_options.termination = static_cast<float>(args.termination);
  render_options.renderer = parse_renderer(args.renderer);
  render_options.voxel_records = !args.compact_memory;
  render_options.threads = args.threads_given ? args.threads : default_render_threads(ranks_on_this_node());
  warn_if_threads_exceed_cores(comm, render_options.threads, "sortlast render");
  const FramePlan plan{method, format, options, png_paths, npy_paths, orbit};
  const SceneBricks bricks(std::move(part));
  return visit_format(format, [&](auto pixel) {
    return render_frames<decltype(pixel)>(comm, args, plan, bricks, tf, render_options, t_read, progress);
  });
}

}  // namespace

void add_render_command(CLI::App& app, CommandRunner& runner) {
  auto args = std::make_shared<RenderArgs>();
  CLI::App* sub = app.add_subcommand("render", "sort-last parallel volume rendering: partition, ray-cast, composite");
  add_view_options(sub, *args);
  add_compositing_options(sub, *args);
  sub->add_option("--format", args->format, "pixel format while compositing: ga64, rgba32, ga32, rgba8")
      ->capture_default_str();
  sub->add_option("--step", args->step, "sample distance as a fraction of the smallest voxel spacing")
      ->capture_default_str();
  sub->add_option("--termination", args->termination,
                  "a ray stops in a brick once its opacity there reaches this, in (0, 1] (VTK's fixed-point ray "
                  "caster stops at 1 - 255/32767, about 0.9922)")
      ->capture_default_str();
  sub->add_option("--renderer", args->renderer,
                  "simd: packets of samples on the CPU's widest instruction set; scalar: one sample at a time "
                  "(the reference)")
      ->capture_default_str();
  sub->add_option("--split", args->split,
                  "how the k-d bricks are cut: views (each cut on the longer axes that this run's rays cross least, "
                  "so that an orbit about z cuts z) or longest (the physically longest axis)")
      ->capture_default_str();
  sub->add_flag("--compact-memory", args->compact_memory,
                "shade from the compact voxels alone: without the SIMD renderer's voxel records (each integer voxel "
                "with its gradient, 8 bytes a voxel, made once per brick), slower and 8 bytes a voxel smaller");
  sub->add_option("--out", args->out, "final image as PNG (over black); empty for none")->capture_default_str();
  sub->add_option("--npy", args->npy, "also write the final image as .npy (H, W, channels)");
  sub->add_option("--stats", args->stats, "write statistics as JSON");
  sub->add_option("--data-dir", args->data_dir, "folder of the named volumes (else $SORTLAST_DATA, else the source tree's data/)");
  sub->add_option("--raw-dims", args->raw_dims, "dimensions XxYxZ of a raw --volume file");
  sub->add_option("--raw-type", args->raw_type, "voxel type of a raw --volume file: uint8 int8 uint16 int16 uint32 int32 float32 float64");
  sub->add_option("--raw-endian", args->raw_endian, "byte order of a raw --volume file: little or big")->capture_default_str();
  sub->add_option("--raw-spacing", args->raw_spacing, "voxel spacing of a raw --volume file (three numbers)")->expected(3);
  sub->add_option("--save-subimages", args->save_subimages,
                  "also write every rank's subimage (float32 RGBA) as FOLDER/sub_NNN.npy, numbered front to back");
  sub->add_option("--repeat", args->repeat, "composite the same subimages this many times; times are medians")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  sub->add_option("--threads", args->threads,
                  "threads casting rays in each rank (default: the rank's cores, its affinity mask shared "
                  "among the ranks on its node)");
  sub->add_option("--frames", args->frames,
                  "render this many frames, the azimuth turning by --orbit degrees from each to the next; --out "
                  "and --npy take a pattern such as orbit/frame_%04d.png, else get _0000, _0001, ... before "
                  "the extension")
      ->capture_default_str();
  CLI::Option* orbit = sub->add_option("--orbit", args->orbit, "degrees of azimuth per frame (default 360 / --frames)");
  sub->add_option("--movie", args->movie, "also write the frames as an H.264 MP4 movie through ffmpeg (from PATH, or $SORTLAST_FFMPEG)");
  sub->add_option("--movie-fps", args->movie_fps, "frames per second of the --movie")->capture_default_str();
  sub->add_flag("--quiet", args->quiet, "no progress lines, no progress bar");
  sub->add_flag("--strict", args->strict, "refuse a volume with NaN or infinite voxels (else they are transparent)");
  sub->callback([args, sub, orbit, &runner] {
    args->threads_given = sub->count("--threads") > 0;
    args->orbit_given = orbit->count() > 0;
    runner = [args](Communicator& comm) { return run(comm, *args); };
  });
}

}  // namespace sortlast::app
