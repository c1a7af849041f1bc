// `sortlast composite`: composites subimages rendered anywhere, one .npy file per rank, listed
// front to back, and writes the final image and the statistics from rank 0.
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>

#include "command.hpp"
#include "sortlast/composite/compositor.hpp"
#include "sortlast/io/atomic_file.hpp"
#include "sortlast/io/image_io.hpp"
#include "sortlast/io/npy.hpp"
#include "sortlast/io/png.hpp"
#include "sortlast/io/stats_json.hpp"

namespace sortlast::app {
namespace {

struct CompositeArgs : CompositingChoice {
  std::string format;  // empty: from the input arrays
  std::string op = "over";  // the compositing operator: over, or depth for (H, W, 5) RGBA + depth
  std::string out;
  std::string png;
  std::string stats;
  std::vector<std::string> images;
  int repeat = 1;
  std::string keep_distributed;  // a folder: every rank writes its piece there, no gather
  bool sanitize = false;  // clamp NaN, infinite, negative and opacity > 1 values instead of refusing
};

// Every rank's array must have the shape and dtype of rank 0's.
std::string check_same_shape(Communicator& comm, const NpyArray& mine, const CompositeArgs& args) {
  const std::string my_shape = npy_shape_string(mine.shape) + " " + std::string(npy_type_name(mine.type));
  Bytes first(my_shape.size());
  std::memcpy(first.data(), my_shape.data(), my_shape.size());
  comm.broadcast(first, 0);
  const std::string reference(reinterpret_cast<const char*>(first.data()), first.size());
  if (reference == my_shape) return {};
  return args.images[static_cast<std::size_t>(comm.rank())] + " has shape " + my_shape + " but " + args.images[0] +
         " has " + reference;
}

// Writes this rank's part of a distributed final image: DIR/piece_RRR.npy, the rectangle of its
// region as (height, width, channels) with the pixels of other ranks blank (only interleaved
// schedules have any), and DIR/piece_RRR.json, the region and the image size.
template <class P>
void write_piece(const std::string& folder, int rank, const CompositeFrame<P>& frame, NpyType type) {
  const Region& piece = frame.piece;
  const Rect& r = piece.rect;
  Image<P> pixels(r.width(), r.height());
  for_each_span(piece, r, frame.width, [&](const Span& s) {
    for (std::int64_t i = 0; i < s.count; ++i) {
      const std::int64_t at = s.start + i * s.step;
      pixels.at(at % frame.width - r.x0, at / frame.width - r.y0) = frame.pixels[static_cast<std::size_t>(at)];
    }
  });
  char name[32];
  std::snprintf(name, sizeof name, "piece_%03d", rank);
  const std::filesystem::path base = std::filesystem::path(folder) / name;
  write_npy(base.string() + ".npy", npy_from_image(pixels, type));
  const nlohmann::json region = {{"rank", rank},     {"width", frame.width}, {"height", frame.height},
                                 {"x0", r.x0},       {"y0", r.y0},           {"x1", r.x1},
                                 {"y1", r.y1},       {"phase", piece.phase}, {"stride", piece.stride}};
  const std::string text = region.dump(2) + "\n";
  write_file_atomically(base.string() + ".json", std::as_bytes(std::span(text)));
}

CompositeOptions options_from(const CompositeArgs& args) {
  CompositeOptions options = api::compositing_options(args.parsed());
  options.op = parse_operator(args.op);
  return options;
}

template <class P>
std::string composite_and_write(Communicator& comm, const NpyArray& input, const CompositeArgs& args,
                                PixelFormat format) {
  const std::string& name = args.images[static_cast<std::size_t>(comm.rank())];
  Image<P> local;
  if (any_rank_failed(comm, attempt([&] { local = image_from_npy<P>(input, name); }))) return "failed";
  const std::int64_t width = local.width(), height = local.height();
  const CompositeOptions options = options_from(args);
  const Method& method = options.method;
  if (any_rank_failed(comm, attempt([&] {
        plan_for(options, comm.size(), comm.rank(), width, height, format);
      })))
    return "failed";
  // One compositor for every repetition: the later ones reuse its plan and buffers. Each call
  // starts with a barrier, so t_frame counts from a common start.
  std::optional<Compositor<P>> compositor;
  if (any_rank_failed(comm, attempt([&] { compositor.emplace(comm, width, height, options); })))
    return "failed";
  const FrameTarget target{0, !args.keep_distributed.empty()};
  const CompositeFrame<P>* frame = nullptr;
  std::vector<Summary> runs;
  for (int i = 0; i < args.repeat; ++i) {
    frame = &compositor->composite(std::span<const P>(local.data(), local.pixels().size()), {}, target);
    runs.push_back(frame->summary);
  }
  std::string error;
  if (target.keep_distributed) error = attempt([&] { write_piece(args.keep_distributed, comm.rank(), *frame, input.type); });
  if (any_rank_failed(comm, error)) return "failed";
  error = comm.rank() != 0 ? std::string() : attempt([&] {
    if (!target.keep_distributed) {
      Image<P> final_image = compositor->release_image();
      if constexpr (!std::is_same_v<P, RGBAZ32>) put_behind(std::span<P>(final_image.data(), final_image.pixels().size()), args.parsed().background);
      write_npy(args.out, npy_from_image(final_image, input.type));
      if (!args.png.empty()) write_png(args.png, final_image);
    }
    if (!args.stats.empty()) {
      auto json = stats_to_json(method, format, width, height, frame->all, runs);
      json["parts"] = parts_by_content(options) ? "content" : "fixed";
      const std::string text = json.dump(2) + "\n";
      write_file_atomically(args.stats, std::as_bytes(std::span(text)));
    }
  });
  return any_rank_failed(comm, error) ? "failed" : "";
}

int run(Communicator& comm, const CompositeArgs& args) {
  const int ranks = comm.size();
  std::string error = attempt([&] {
    if (static_cast<int>(args.images.size()) != ranks)
      throw std::invalid_argument("composite got " + std::to_string(args.images.size()) + " images for " +
                                  std::to_string(ranks) + " ranks: pass exactly one image per rank, front to back");
    const api::Options options = args.parsed();
    (void)options_from(args);
    if (!args.format.empty()) parse_format(args.format);
    if (!options.background.empty() && parse_operator(args.op) == Operator::depth)
      throw std::invalid_argument("--background is for --operator over, not depth");
    if (args.out.empty() == args.keep_distributed.empty())
      throw std::invalid_argument("composite needs exactly one of --out (gather the final image on rank 0) and "
                                  "--keep-distributed DIR (one piece per rank)");
    if (!args.keep_distributed.empty() && !std::filesystem::is_directory(args.keep_distributed))
      throw std::invalid_argument("--keep-distributed " + args.keep_distributed + ": not a folder");
    if (!args.keep_distributed.empty() && !args.png.empty())
      throw std::invalid_argument("--png needs the gathered image: it cannot go with --keep-distributed");
  });
  for (const auto& [path, option] : {std::pair{args.out, "--out"}, {args.png, "--png"}, {args.stats, "--stats"}})
    if (error.empty()) error = check_output_folder(path, option);
  if (any_rank_failed(comm, error)) return 1;

  NpyArray input;
  PixelFormat format{};
  const std::string& name = args.images[static_cast<std::size_t>(comm.rank())];
  error = attempt([&] {
    input = read_npy(name);
    format = args.format.empty() ? default_format_for(input, name) : parse_format(args.format);
    const int channels = static_cast<int>(input.shape.size() == 3 ? input.shape[2] : 0);
    if (channels != format_channels(format))
      throw std::invalid_argument(name + ": --format " + std::string(format_name(format)) + " has " +
                                  std::to_string(format_channels(format)) + " channels but the image has " +
                                  std::to_string(channels));
    const Operator op = parse_operator(args.op);
    if (op == Operator::depth && format != PixelFormat::rgbaz32)
      throw std::invalid_argument(name + ": --operator depth needs (H, W, 5) images of RGBA + depth (format rgbaz32), not " +
                                  std::string(format_name(format)) + " with " + std::to_string(channels) + " channels");
    if (op != Operator::depth && format == PixelFormat::rgbaz32)
      throw std::invalid_argument(name + ": RGBA + depth images (format rgbaz32) are composited with --operator depth, not " +
                                  std::string(operator_name(op)));
    const std::size_t given = args.parsed().background.size();
    if (given != 0 && given != static_cast<std::size_t>(channels))
      throw std::invalid_argument(name + ": --background has " + std::to_string(given) + " values but the image has " +
                                  std::to_string(channels) + " channels");
    const std::int64_t clamped = check_pixel_values(input, name, args.sanitize);
    if (clamped > 0) {
      std::fprintf(stderr, "sortlast: warning: %s: --sanitize clamped %lld values (NaN, infinite, negative or opacity above 1)\n",
                   name.c_str(), static_cast<long long>(clamped));
      std::fflush(stderr);
    }
  });
  if (any_rank_failed(comm, error)) return 1;
  if (any_rank_failed(comm, check_same_shape(comm, input, args))) return 1;

  const std::string failed = visit_format(format, [&](auto pixel) {
    return composite_and_write<decltype(pixel)>(comm, input, args, format);
  });
  return failed.empty() ? 0 : 1;
}

}  // namespace

void add_composite_command(CLI::App& app, CommandRunner& runner) {
  auto args = std::make_shared<CompositeArgs>();
  CLI::App* sub = app.add_subcommand("composite", "composite one subimage per rank (.npy, front to back) into one image");
  add_compositing_options(sub, *args, {"rounding"});
  sub->add_option("--format", args->format,
                  "pixel format while compositing: ga64, rgba32, ga32, rgba8, rgbaz32 (default: from the input)");
  sub->add_option("--operator", args->op,
                  "over (in the listed order) or depth (nearest wins, ties to the earlier image; needs (H, W, 5) "
                  "RGBA + depth images)")
      ->capture_default_str();
    sub->add_option("--out", args->out, "final image as .npy (the input's shape and dtype)");
  sub->add_option("--keep-distributed", args->keep_distributed,
                  "instead of --out, leave the final image distributed: every rank writes DIR/piece_RRR.npy (the "
                  "rectangle of its region, (h, w, channels), other ranks' pixels blank) and DIR/piece_RRR.json (x0 "
                  "y0 x1 y1 phase stride of the region, image width and height)");
  sub->add_option("--png", args->png, "also write the final image as PNG (over black)");
  sub->add_option("--stats", args->stats, "write statistics as JSON");
  sub->add_option("--repeat", args->repeat, "composite the same subimages this many times; times are medians")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  sub->add_flag("--sanitize", args->sanitize,
                "clamp NaN, infinite and negative values to 0 and opacities above 1 to 1 instead of refusing them");
  sub->add_option("images", args->images, "one .npy per rank, front to back: (H, W, 2) or (H, W, 4), float32 or float64; "
                  "(H, W, 5) RGBA + depth with --operator depth")
      ->required();
  sub->callback([args, &runner] { runner = [args](Communicator& comm) { return run(comm, *args); }; });
}

}  // namespace sortlast::app
