// `sortlast composite`: composites subimages rendered anywhere, one .npy file per rank, listed
// front to back, and writes the final image and the statistics from rank 0.
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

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

CompositeOptions options_from(const CompositeArgs& args, const Method& method) {
  CompositeOptions options{method, {}, parse_remainder(args.remainder), args.radix, parse_wire_format(args.wire)};
  options.op = parse_operator(args.op);
  return options;
}

template <class P>
std::string composite_and_write(Communicator& comm, const NpyArray& input, const CompositeArgs& args, const Method& method,
                                PixelFormat format) {
  const std::string& name = args.images[static_cast<std::size_t>(comm.rank())];
  Image<P> local;
  if (any_rank_failed(comm, attempt([&] { local = image_from_npy<P>(input, name); }))) return "failed";
  const std::int64_t width = local.width(), height = local.height();
  const CompositeOptions options = options_from(args, method);
  if (any_rank_failed(comm, attempt([&] {
        if (!method.serial) plans_for(options, comm.size(), width, height, format);
      })))
    return "failed";
  // Each repetition composites a fresh copy of the same subimage, made before the barrier so
  // that all ranks start compositing together and no copy counts as another rank's waiting.
  CompositeResult<P> result;
  std::vector<Summary> runs;
  for (int i = 0; i < args.repeat; ++i) {
    Image<P> subimage = i + 1 < args.repeat ? Image<P>(local) : std::move(local);
    comm.barrier();
    result = composite(comm, std::move(subimage), options);
    runs.push_back(result.summary);
  }
  const std::string error = comm.rank() != 0 ? std::string() : attempt([&] {
    write_npy(args.out, npy_from_image(result.image, input.type));
    if (!args.png.empty()) write_png(args.png, result.image);
    if (!args.stats.empty()) {
      const auto json = stats_to_json(method, format, width, height, result.all, runs);
      const std::string text = json.dump(2) + "\n";
      write_file_atomically(args.stats, std::as_bytes(std::span(text)));
    }
  });
  return any_rank_failed(comm, error) ? "failed" : "";
}

int run(Communicator& comm, const CompositeArgs& args) {
  const int ranks = comm.size();
  Method method;
  std::string error = attempt([&] {
    if (static_cast<int>(args.images.size()) != ranks)
      throw std::invalid_argument("composite got " + std::to_string(args.images.size()) + " images for " +
                                  std::to_string(ranks) + " ranks: pass exactly one image per rank, front to back");
    method = parse_method(args.method);
    parse_remainder(args.remainder);
    parse_wire_format(args.wire);
    parse_operator(args.op);
    if (!args.format.empty()) parse_format(args.format);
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
    return composite_and_write<decltype(pixel)>(comm, input, args, method, format);
  });
  return failed.empty() ? 0 : 1;
}

}  // namespace

void add_composite_command(CLI::App& app, CommandRunner& runner) {
  auto args = std::make_shared<CompositeArgs>();
  CLI::App* sub = app.add_subcommand("composite", "composite one subimage per rank (.npy, front to back) into one image");
  add_compositing_options(sub, *args);
  sub->add_option("--format", args->format,
                  "pixel format while compositing: ga64, rgba32, ga32, rgba8, rgbaz32 (default: from the input)");
  sub->add_option("--operator", args->op,
                  "over (in the listed order) or depth (nearest wins, ties to the earlier image; needs (H, W, 5) "
                  "RGBA + depth images)")
      ->capture_default_str();
  sub->add_option("--out", args->out, "final image as .npy (the input's shape and dtype)")->required();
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
