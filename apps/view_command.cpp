// `sortlast view`: explore a volume in a web browser, rendered and composited by every rank. A
// shell over view/view_session.hpp: the options, the signals, and how the process ends.
#include <mpi.h>

#include <charconv>
#include <chrono>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>

#include "command.hpp"
#include "sortlast/comm/mpi_communicator.hpp"
#include "sortlast/io/frame_paths.hpp"
#include "sortlast/view/view_session.hpp"

namespace sortlast::app {
namespace {

struct ViewArgs {
  view::SessionOptions session;
  SettingFlags settings;  // the rows of api::settings_table(), into session.settings
  std::string size = "768";
  std::string steps;  // A:B[:S]: --volume is a pattern numbered by these
  int port = 8080;
};

// The files of the series --volume PATTERN --steps A:B[:S], and its step numbers, into `session`.
void use_series(view::SessionOptions& session, const std::string& steps) {
  session.steps = parse_steps(steps);
  const FramePaths pattern(session.volume, 1, "--volume");
  if (!pattern.numbered())
    throw std::invalid_argument("--volume " + session.volume +
                                ": --steps needs a file pattern with one integer conversion, such as run/step_%04d.vti");
  for (const std::int64_t step : session.steps) session.step_volumes.push_back(pattern.path(step));
}

// "N" (a square) or "WxH".
std::pair<std::int64_t, std::int64_t> parse_size(const std::string& text) {
  const auto number = [&](std::string_view part) {
    std::int64_t v = 0;
    const auto [end, ec] = std::from_chars(part.data(), part.data() + part.size(), v);
    if (ec != std::errc() || end != part.data() + part.size() || part.empty())
      throw std::invalid_argument("--size " + text + ": expected N or WxH, for example 768 or 1024x640");
    return v;
  };
  const auto x = text.find('x');
  if (x == std::string::npos) {
    const std::int64_t n = number(text);
    return {n, n};
  }
  return {number(std::string_view(text).substr(0, x)), number(std::string_view(text).substr(x + 1))};
}

int run(Communicator& comm, ViewArgs args) {
  const std::string error = attempt([&] {
    const auto [w, h] = parse_size(args.size);
    args.session.width = w;
    args.session.height = h;
    if (!args.steps.empty()) use_series(args.session, args.steps);
    args.settings.apply([&](const std::string& name, const std::string& text, const std::string& flag) {
      api::set_setting(args.session.settings, name, text, flag);
    });
  });
  if (any_rank_failed(comm, error)) return 1;
  if (args.session.settings.threads > 0)
    warn_if_threads_exceed_cores(comm, args.session.settings.threads, "sortlast view");
  args.session.port = static_cast<std::uint16_t>(args.port);
  const view::StopSignals signals;
  const int code = view::run_view_session(MPI_COMM_WORLD, args.session, [&] { return signals.requested(); });
  if (code != 0) return code;
  // Stopped by a signal. When it came through mpirun, mpirun is tearing the job down: Open MPI
  // 4.1's passes SIGTERM to the ranks a second after its own SIGINT or SIGTERM and SIGKILL a
  // second after that, and MPI_Finalize meanwhile waits about two seconds for it. So
  // MPI_Finalize gets a moment (enough when the ranks were signalled directly); then the rank
  // ends with 0 all the same.
  finalize_mpi_within(std::chrono::milliseconds(300), 0);
  return 0;
}

}  // namespace

void add_view_command(CLI::App& app, CommandRunner& runner) {
  auto args = std::make_shared<ViewArgs>();
  view::SessionOptions& s = args->session;
  CLI::App* sub = app.add_subcommand(
      "view", "explore a volume in a web browser: rank 0 serves the page, every rank renders and composites");
  sub->add_option("--volume", s.volume,
                  "ct-head, mri-head, brainsmall, cube[:N|:XxYxZ], sphere[:...], marschner-lobb[:...], or a "
                  ".vti, .mha/.mhd, file.h5:/dataset, .nrrd/.nhdr, .nii/.nii.gz or .den file")
      ->capture_default_str();
  sub->add_option("--array", s.array, "the point data array of a .vti --volume (default: its active scalars, else its first)");
  sub->add_option("--steps", args->steps,
                  "A:B[:S]: a time series, --volume a file pattern such as 'run/step_%04d.vti' numbered A, A+S, ... "
                  "up to B; the page's step slider chooses the step");
  sub->add_option("--transfer", s.transfer, transfer_help() + " (at start)")
      ->capture_default_str();
  sub->add_option("--port", args->port, "TCP port of the page; 0 takes any free port (the printed address has it)")
      ->check(CLI::Range(0, 65535))
      ->capture_default_str();
  sub->add_option("--bind", s.bind,
                  "address to listen on; anything but loopback lets other machines reach the page (guarded by its "
                  "token only)")
      ->capture_default_str();
  sub->add_option("--size", args->size, "image size at start, N or WxH (the page chooses its own from then on)")
      ->capture_default_str();
  const api::RenderSettings defaults;
  args->settings.add(sub, api::settings_table(), [defaults](std::string_view name) { return api::setting_text(defaults, name); },
                     {"shading"});
  sub->add_option("--data-dir", s.data_dir, "folder of the named volumes (else $SORTLAST_DATA, else the source tree's data/)");
  sub->callback([args, &runner] { runner = [args](Communicator& comm) { return run(comm, *args); }; });
}

}  // namespace sortlast::app
