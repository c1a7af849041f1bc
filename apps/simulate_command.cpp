// `sortlast simulate`: the scaling simulator. Renders a volume split into P bricks in this one
// process, then composites the P subimages with each method for P virtual ranks, delivering
// messages in memory, and reports per-round message sizes, Mmax and network-model times.
#include <cstdio>
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "command.hpp"
#include "sortlast/composite/network_model.hpp"
#include "sortlast/composite/simulator.hpp"
#include "sortlast/io/atomic_file.hpp"
#include "sortlast/io/image_io.hpp"
#include "sortlast/io/npy.hpp"
#include "sortlast/io/png.hpp"
#include "sortlast/partition/brick.hpp"
#include "sortlast/render/camera.hpp"
#include "sortlast/render/pixel_convert.hpp"
#include "sortlast/render/raycast.hpp"
#include "sortlast/render/transfer_function.hpp"
#include "sortlast/volume/load.hpp"

namespace sortlast::app {
namespace {

struct SimulateArgs : ViewChoice, CompositingChoice {
  std::vector<int> ranks{2, 4, 8, 16, 32, 64};
  std::vector<std::string> methods{"bs", "bsbr", "bslc", "bsbrc"};
  std::string format = "rgba32";
  std::string data_dir, stats, csv, npy;
  bool quiet = false;
};

// The largest and the summed bytes received in each round, over all virtual ranks.
nlohmann::json round_sizes(const std::vector<RankStats>& all) {
  nlohmann::json rounds = nlohmann::json::array();
  const std::size_t n = all.empty() ? 0 : all[0].stages.size();
  for (std::size_t k = 0; k < n; ++k) {
    std::int64_t largest = 0, total = 0, messages = 0;
    for (const RankStats& r : all) {
      largest = std::max(largest, r.stages[k].bytes_received);
      total += r.stages[k].bytes_received;
      messages += r.stages[k].messages_received;
    }
    rounds.push_back({{"round", k + 1}, {"max_bytes_received", largest}, {"bytes", total}, {"messages", messages}});
  }
  return rounds;
}

template <class P>
nlohmann::json simulate_ranks(const SimulateArgs& args, const Volume& volume, const TransferFunction& tf,
                              const Camera& camera, int ranks, std::vector<nlohmann::json>& csv_rows) {
  const VolumeInfo info = volume_info(volume);
  // The bricks `sortlast render` cuts for this one view (--split views).
  const std::vector<ViewSpec> views{{args.azimuth, args.elevation, args.zoom, args.perspective}};
  const KdTree tree = KdTree::build(volume.dims, ranks, volume.spacing, rays_along(views));
  const VolumeFrame frame{info.dims, info.spacing};
  const std::vector<int> order = visibility_order(tree, camera, frame);

  // Rendering: each brick into its own subimage, which occupies memory only where it is not blank.
  std::vector<Image<P>> subimages;
  std::vector<Rect> rects;  // each subimage's bounding rectangle, found once
  double nonblank = 0, t_render = 0;
  for (int b = 0; b < ranks; ++b) {
    RenderStats stats;
    const Image<RGBA32> rendered = render_brick(extract_brick(volume, tree.brick(b)), info, tf, camera, {}, &stats);
    t_render += stats.seconds;
    const Rect rect = bounding_rect(rendered);
    Image<P> sub(rendered.width(), rendered.height());
    for (std::int64_t y = rect.y0; y < rect.y1; ++y)
      for (std::int64_t x = rect.x0; x < rect.x1; ++x) sub.at(x, y) = convert_pixel<P>(rendered.at(x, y));
    nonblank += static_cast<double>(count_nonblank(sub, rect)) / static_cast<double>(sub.pixel_count());
    subimages.push_back(std::move(sub));
    rects.push_back(rect);
  }

  nlohmann::json cases = nlohmann::json::array();
  const double memory = physical_memory_bytes();
  for (const std::string& name : args.methods) {
    const Method method = parse_method(name);
    // The simulator holds one group of exchanging ranks' messages at a time; with the full
    // encoding, direct send's one group is every rank, each sending nearly a whole image. Cases
    // that would not fit in memory are skipped, saying so.
    const double touched = static_cast<double>(ranks) * static_cast<double>(args.size * args.size) *
                           static_cast<double>(sizeof(P));
    if (!method.serial && method.encoding == EncodingKind::full && method.schedule == ScheduleKind::direct &&
        ranks > 1 && touched > 0.6 * memory) {
      std::printf("sortlast simulate: P=%d %-12s skipped: would hold %.1f GB of %.1f GB memory\n", ranks,
                  method_name(method).c_str(), touched / 1e9, memory / 1e9);
      cases.push_back({{"ranks", ranks}, {"method", method_name(method)}, {"skipped", "memory"}});
      continue;
    }
    api::Options chosen = args.parsed();
    chosen.method = method_name(method);
    CompositeOptions options = api::compositing_options(chosen);
    options.order = order;
    std::vector<Image<P>> copies;
    for (std::size_t b = 0; b < subimages.size(); ++b) copies.push_back(sparse_copy(subimages[b], rects[b]));
    const SimulationResult<P> result = simulate(std::move(copies), options);
    const double sp2 = modelled_comm_time(result.all, sp2_network());
    const double cluster = modelled_comm_time(result.all, cluster_network());
    nlohmann::json row{{"ranks", ranks},
                       {"method", method_name(method)},
                       {"m_max", result.summary.m_max},
                       {"bytes_sent", result.summary.bytes_sent},
                       {"t_comp", result.summary.t_comp},
                       {"t_model_sp2", sp2},
                       {"t_model_cluster", cluster},
                       {"nonblank_fraction", nonblank / ranks},
                       {"rounds", round_sizes(result.all)}};
    if (!args.quiet)
      std::printf("sortlast simulate: P=%d %-12s m_max %12lld B  t_comp %.4f s  modelled comm sp2 %.4f s, cluster %.6f s\n",
                  ranks, method_name(method).c_str(), static_cast<long long>(result.summary.m_max), result.summary.t_comp,
                  sp2, cluster);
    csv_rows.push_back(row);
    cases.push_back(row);
    if (!args.npy.empty()) write_npy(args.npy, npy_from_image(result.image, NpyType::float32));
  }
  std::fflush(stdout);
  return {{"ranks", ranks}, {"t_render_sum", t_render}, {"cases", cases}};
}

int run(Communicator& comm, const SimulateArgs& args) {
  if (comm.size() != 1) {
    any_rank_failed(comm, "simulate runs all virtual ranks in one process: start it without mpirun (or with -n 1)");
    return 1;
  }
  try {
    if (!args.npy.empty() && (args.ranks.size() != 1 || args.methods.size() != 1))
      throw std::invalid_argument("--npy needs exactly one --ranks and one --methods value");
    for (int p : args.ranks)
      if (p < 1 || p > 65536) throw std::invalid_argument("--ranks " + std::to_string(p) + " is not in 1..65536");
    for (const std::string& m : args.methods) parse_method(m);
    (void)args.parsed();
    const PixelFormat format = parse_format(args.format);
    check_operator(Operator::over, format);  // volume rendering composites with over only
    const TransferFunction tf = parse_transfer_function(transfer_function_text(args.transfer), "--transfer " + args.transfer);
    const Volume volume = load_volume(args.volume, resolve_data_dir(args.data_dir, source_data_dir()));
    const VolumeFrame frame{volume.dims, volume.spacing};
    const Camera camera = make_camera({args.azimuth, args.elevation, args.zoom, args.perspective}, frame, args.size, args.size);

    nlohmann::json out{{"volume", volume.source}, {"transfer", args.transfer}, {"size", args.size},
                       {"format", format_name(format)}, {"remainder", args.parsed().remainder}, {"wire_format", args.parsed().wire},
                       {"parts", args.parsed().parts},
                       {"networks", {{{"name", sp2_network().name}, {"latency", sp2_network().latency},
                                      {"seconds_per_byte", sp2_network().seconds_per_byte}},
                                     {{"name", cluster_network().name}, {"latency", cluster_network().latency},
                                      {"seconds_per_byte", cluster_network().seconds_per_byte}}}},
                       {"runs", nlohmann::json::array()}};
    std::vector<nlohmann::json> rows;
    for (int p : args.ranks)
      out["runs"].push_back(visit_format(format, [&](auto pixel) {
        return simulate_ranks<decltype(pixel)>(args, volume, tf, camera, p, rows);
      }));
    if (!args.stats.empty()) {
      const std::string text = out.dump(2) + "\n";
      write_file_atomically(args.stats, std::as_bytes(std::span(text)));
    }
    if (!args.csv.empty()) {
      std::string text = "sample,size,ranks,method,m_max,bytes_sent,t_comp,t_model_sp2,t_model_cluster,nonblank_fraction\n";
      for (const auto& r : rows) {
        char line[512];
        std::snprintf(line, sizeof line, "%s,%lld,%d,%s,%lld,%lld,%.6g,%.6g,%.6g,%.6g\n", args.transfer.c_str(),
                      static_cast<long long>(args.size), r["ranks"].get<int>(), r["method"].get<std::string>().c_str(),
                      r["m_max"].get<long long>(), r["bytes_sent"].get<long long>(), r["t_comp"].get<double>(),
                      r["t_model_sp2"].get<double>(), r["t_model_cluster"].get<double>(),
                      r["nonblank_fraction"].get<double>());
        text += line;
      }
      write_file_atomically(args.csv, std::as_bytes(std::span(text)));
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "sortlast: error: %s\n", e.what());
    return 1;
  }
  return 0;
}

}  // namespace

void add_simulate_command(CLI::App& app, CommandRunner& runner) {
  auto args = std::make_shared<SimulateArgs>();
  CLI::App* sub = app.add_subcommand("simulate", "scaling simulator: P virtual ranks in one process, messages in memory");
  sub->add_option("--ranks", args->ranks, "virtual process counts, e.g. 2,4,8,...,4096")->delimiter(',')->allow_extra_args(false);
  sub->add_option("--methods", args->methods, "methods to simulate, e.g. bs,bsbrc,radixk-auto")
      ->delimiter(',')
      ->allow_extra_args(false);
  add_view_options(sub, *args);
  sub->add_option("--format", args->format, "pixel format while compositing")->capture_default_str();
  // --methods lists the methods; the background and the 8-bit rounding change no byte counts.
  add_compositing_options(sub, *args, {"method", "background", "rounding"});
  sub->add_option("--data-dir", args->data_dir, "as for render");
  sub->add_option("--stats", args->stats, "write everything measured as JSON");
  sub->add_option("--csv", args->csv, "write one row per process count and method as CSV");
  sub->add_option("--npy", args->npy, "write the final image as .npy (one --ranks and one --methods value only)");
  sub->add_flag("--quiet", args->quiet, "no progress lines");
  sub->callback([args, &runner] { runner = [args](Communicator& comm) { return run(comm, *args); }; });
}

}  // namespace sortlast::app
