// `sortlast render`: the whole sort-last pipeline of the paper's Figure 1. Rank 0 reads the
// volume; the partitioning phase hands every rank a k-d brick; each rank ray-casts its brick into
// a full-size subimage; the subimages are composited in visibility order; rank 0 writes the PNG,
// optionally the .npy and the statistics.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <optional>

#include "command.hpp"
#include "sortlast/composite/compositor.hpp"
#include "sortlast/io/atomic_file.hpp"
#include "sortlast/io/image_io.hpp"
#include "sortlast/io/npy.hpp"
#include "sortlast/io/png.hpp"
#include "sortlast/io/stats_json.hpp"
#include "sortlast/partition/brick.hpp"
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
  std::string out = "sortlast.png";
  std::string npy, stats, data_dir;
  std::string raw_dims, raw_type, raw_endian = "little";
  std::vector<double> raw_spacing;
  bool quiet = false;
  std::string save_subimages;
  int repeat = 1;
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

// What each rank measured about its subimage, gathered to rank 0 for the statistics.
struct SubimageStats {
  double nonblank_fraction = 0;  // non-blank pixels / all pixels
  double rect_fraction = 0;      // bounding rectangle of the non-blank pixels / all pixels
  double rect_density = 0;       // non-blank pixels / bounding rectangle (0 when empty)
  double t_partition = 0, t_render = 0;
  double rays = 0, samples = 0;
  double t_render_cpu = 0, t_prepare = 0, threads = 1, shaded = 0, skipped_empty = 0, skipped_terminated = 0;
  double brick_bytes = 0, brick_voxels = 0;
};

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

template <class P>
int composite_and_write(Communicator& comm, Image<RGBA32> rendered, const CompositeOptions& options,
                        const RenderArgs& args, const Method& method, PixelFormat format,
                        const Partition& part, const SubimageStats& mine, double t_read,
                        const Progress& progress) {
  const std::int64_t width = rendered.width(), height = rendered.height();
  Image<P> local = convert_image<P>(rendered);
  rendered = Image<RGBA32>();
  // Each repetition composites a fresh copy of the same subimage, made before the barrier so
  // that all ranks start compositing together and no copy counts as another rank's waiting.
  CompositeResult<P> result;
  std::vector<Summary> runs;
  double t_composite = 0;
  for (int i = 0; i < args.repeat; ++i) {
    Image<P> subimage = i + 1 < args.repeat ? Image<P>(local) : std::move(local);
    comm.barrier();
    const double start = now();
    result = composite(comm, std::move(subimage), options);
    t_composite = comm.max(now() - start);
    runs.push_back(result.summary);
  }
  const std::vector<SubimageStats> subimages = gather_subimage_stats(comm, mine);
  progress.line("composite: %s over %d ranks in %.3f s", method_name(method).c_str(), comm.size(), t_composite);

  const std::string error = comm.rank() != 0 ? std::string() : attempt([&] {
    if (!args.out.empty()) write_png(args.out, result.image);
    if (!args.npy.empty())
      write_npy(args.npy, npy_from_image(result.image, format == PixelFormat::ga64 ? NpyType::float64
                                                                                  : NpyType::float32));
    if (!args.stats.empty()) {
      nlohmann::json json = stats_to_json(method, format, width, height, result.all, runs);
      double t_partition = 0, t_render = 0, samples_all = 0, bytes_per_voxel = 0;
      nlohmann::json sub = nlohmann::json::array();
      for (std::size_t r = 0; r < subimages.size(); ++r) {
        const SubimageStats& s = subimages[r];
        t_partition = std::max(t_partition, s.t_partition);
        t_render = std::max(t_render, s.t_render);
        sub.push_back({{"rank", r},
                       {"nonblank_fraction", s.nonblank_fraction},
                       {"rect_fraction", s.rect_fraction},
                       {"rect_density", s.rect_density},
                       {"t_partition", s.t_partition},
                       {"t_render", s.t_render},
                       {"rays", static_cast<std::int64_t>(s.rays)},
                       {"samples", static_cast<std::int64_t>(s.samples)},
                       {"shaded", static_cast<std::int64_t>(s.shaded)},
                       {"skipped_empty", static_cast<std::int64_t>(s.skipped_empty)},
                       {"skipped_terminated", static_cast<std::int64_t>(s.skipped_terminated)},
                       {"threads", static_cast<int>(s.threads)},
                       {"t_render_cpu", s.t_render_cpu},
                       {"t_prepare", s.t_prepare},
                       {"samples_per_second", s.t_render > 0 ? s.samples / s.t_render : 0.0},
                       {"brick_bytes_per_voxel", s.brick_voxels > 0 ? s.brick_bytes / s.brick_voxels : 0.0}});
        samples_all += s.samples;
        bytes_per_voxel = std::max(bytes_per_voxel, s.brick_voxels > 0 ? s.brick_bytes / s.brick_voxels : 0.0);
        if (json.contains("per_rank") && r < json["per_rank"].size()) {
          json["per_rank"][r]["nonblank_fraction"] = s.nonblank_fraction;
          json["per_rank"][r]["rect_fraction"] = s.rect_fraction;
          json["per_rank"][r]["t_render"] = s.t_render;
          json["per_rank"][r]["t_partition"] = s.t_partition;
        }
      }
      json["t_read"] = t_read;
      json["t_partition"] = t_partition;
      json["t_render"] = t_render;
      json["threads"] = static_cast<int>(subimages.front().threads);
      json["samples_per_second"] = t_render > 0 ? samples_all / t_render : 0.0;  // all ranks' / slowest's time
      json["brick_bytes_per_voxel"] = bytes_per_voxel;  // the largest over ranks
      json["t_composite_wall"] = t_composite;
      json["subimages"] = sub;
      json["volume"] = {{"source", part.info.source},
                        {"dims", part.info.dims},
                        {"spacing", part.info.spacing},
                        {"min", part.info.min_value},
                        {"max", part.info.max_value}};
      json["view"] = {{"transfer", args.transfer}, {"azimuth", args.azimuth}, {"elevation", args.elevation},
                      {"zoom", args.zoom}, {"perspective", args.perspective}, {"step", args.step}};
      json["order"] = options.order;
      const std::string text = json.dump(2) + "\n";
      write_file_atomically(args.stats, std::as_bytes(std::span(text)));
    }
  });
  if (any_rank_failed(comm, error)) return 1;
  if (!args.out.empty()) progress.line("wrote %s", args.out.c_str());
  if (!args.npy.empty()) progress.line("wrote %s", args.npy.c_str());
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
  std::string error = attempt([&] {
    method = parse_method(args.method);
    format = parse_format(args.format);
    options = CompositeOptions{method, {}, parse_remainder(args.remainder), args.radix, parse_wire_format(args.wire)};
    // The compositor's own checks of the process count and options, before any work.
    if (!method.serial) plans_for(options, comm.size(), args.size, args.size, format);
    if (args.size < 1 || args.size > 16384) throw std::invalid_argument("--size must be in 1..16384");
    if (!(args.zoom > 0)) throw std::invalid_argument("--zoom must be positive");
    if (!(args.step > 0) || args.step > 100) throw std::invalid_argument("--step must be in (0, 100]");
    if (args.threads_given && (args.threads < 1 || args.threads > kMaxRenderThreads))
      throw std::invalid_argument("--threads must be in 1.." + std::to_string(kMaxRenderThreads) + ", not " +
                                  std::to_string(args.threads));
    raw = raw_spec(args);
  });
  if (error.empty() && comm.rank() == 0) {
    for (const auto& [path, option] : {std::pair{args.out, "--out"}, {args.npy, "--npy"}, {args.stats, "--stats"}})
      if (error.empty()) error = check_output_folder(path, option);
    if (error.empty() && !args.save_subimages.empty() && !std::filesystem::is_directory(args.save_subimages))
      error = "--save-subimages " + args.save_subimages + ": not a folder";
  }
  Bytes tf_text;
  TransferFunction tf;
  std::unique_ptr<Volume> volume;
  double t_read = 0;
  if (error.empty() && comm.rank() == 0) {
    error = attempt([&] {
      const std::string text = transfer_function_text(args.transfer);
      tf = parse_transfer_function(text, "--transfer " + args.transfer);
      tf_text.resize(text.size());
      std::memcpy(tf_text.data(), text.data(), text.size());
      const double start = now();
      const auto data_dir = resolve_data_dir(args.data_dir, source_data_dir());
      volume = std::make_unique<Volume>(load_volume(args.volume, data_dir, raw));
      t_read = now() - start;
    });
  }
  if (any_rank_failed(comm, error)) return 1;
  if (volume)
    progress.line("read %s: %s voxels, spacing %g %g %g, values %g..%g, in %.3f s", volume->source.c_str(),
                  dims_string(volume->dims).c_str(), volume->spacing[0], volume->spacing[1],
                  volume->spacing[2], static_cast<double>(volume->min_value),
                  static_cast<double>(volume->max_value), t_read);
  comm.broadcast(tf_text, 0);
  if (comm.rank() != 0)
    tf = parse_transfer_function(std::string_view(reinterpret_cast<const char*>(tf_text.data()), tf_text.size()),
                                 "--transfer " + args.transfer);

  // Partitioning phase.
  Partition part = distribute_volume(comm, volume.get());
  volume.reset();
  const double t_partition = comm.max(part.seconds);
  progress.line("partition: %d k-d bricks distributed in %.3f s", comm.size(), t_partition);

  // Rendering phase.
  const VolumeFrame frame{part.info.dims, part.info.spacing};
  Camera camera;
  error = attempt([&] {
    camera = make_camera({args.azimuth, args.elevation, args.zoom, args.perspective}, frame, args.size, args.size);
  });
  if (any_rank_failed(comm, error)) return 1;
  options.order = visibility_order(part.tree, camera, frame);
  RenderOptions render_options;
  render_options.step = args.step;
  render_options.threads = args.threads_given ? args.threads : default_render_threads(ranks_on_this_node());
  RenderStats rstats;
  Image<RGBA32> rendered = render_brick(part.brick, part.info, tf, camera, render_options, &rstats);
  SubimageStats mine;
  {
    const double all = static_cast<double>(rendered.pixel_count());
    const std::int64_t nonblank = count_nonblank(rendered);
    const Rect rect = bounding_rect(rendered);
    mine.nonblank_fraction = static_cast<double>(nonblank) / all;
    mine.rect_fraction = static_cast<double>(rect.area()) / all;
    mine.rect_density = rect.area() > 0 ? static_cast<double>(nonblank) / static_cast<double>(rect.area()) : 0.0;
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
    mine.brick_bytes = static_cast<double>(rstats.brick_bytes);
    mine.brick_voxels = static_cast<double>(part.brick.voxel_count());
  }
  const double t_render = comm.max(rstats.seconds);
  progress.line("render: %lldx%lld %s in %.3f s (slowest rank, %d threads each)", static_cast<long long>(args.size),
                static_cast<long long>(args.size), std::string(format_name(format)).c_str(), t_render,
                render_options.threads);

  // The subimages themselves, for compositing elsewhere: sub_<position>.npy, front to back.
  if (!args.save_subimages.empty()) {
    error = attempt([&] {
      const std::size_t position = static_cast<std::size_t>(
          std::find(options.order.begin(), options.order.end(), comm.rank()) - options.order.begin());
      char name[32];
      std::snprintf(name, sizeof name, "sub_%03zu.npy", position);
      write_npy(std::filesystem::path(args.save_subimages) / name, npy_from_image(rendered, NpyType::float32));
    });
    if (any_rank_failed(comm, error)) return 1;
    progress.line("wrote %d subimages (front to back) to %s", comm.size(), args.save_subimages.c_str());
  }

  // Compositing phase and output.
  return visit_format(format, [&](auto pixel) {
    return composite_and_write<decltype(pixel)>(comm, std::move(rendered), options, args, method, format, part, mine,
                                                t_read, progress);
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
  sub->add_flag("--quiet", args->quiet, "no progress lines");
  sub->callback([args, sub, &runner] {
    args->threads_given = sub->count("--threads") > 0;
    runner = [args](Communicator& comm) { return run(comm, *args); };
  });
}

}  // namespace sortlast::app
