// Each subcommand of `sortlast` lives in its own file and registers itself here: it adds its
// options to the CLI11 app and returns the function that runs it once parsing succeeded.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "sortlast/comm/communicator.hpp"
#include "sortlast/composite/method.hpp"
#include "sortlast/render/threads.hpp"

namespace sortlast::app {

// Runs a parsed subcommand on every rank; returns the process exit code.
using CommandRunner = std::function<int(Communicator&)>;


// Prints one warning, from rank 0, when `threads` ray-casting threads exceed the cores the
// launcher left some rank (Open MPI binds each of up to two ranks to one core): they share them
// and run no faster. Collective.
inline void warn_if_threads_exceed_cores(Communicator& comm, int threads, const char* command) {
  const int cores = available_cores();
  const std::int64_t crowded = comm.max(std::int64_t{threads > cores ? 1 : 0});
  if (crowded != 0 && comm.rank() == 0)
    std::fprintf(stderr,
                 "%s: warning: --threads %d on a rank bound to fewer cores (rank 0 has %d): the threads share "
                 "them; with mpirun, --bind-to none (or --map-by slot:PE=N) gives each rank its cores\n",
                 command, threads, cores);
}

// "" when `path` is empty or its folder exists; otherwise the error line naming `option`.
inline std::string check_output_folder(const std::string& path, const char* option) {
  if (path.empty()) return {};
  const std::filesystem::path parent = std::filesystem::absolute(path).parent_path();
  if (!std::filesystem::is_directory(parent))
    return std::string(option) + " " + path + ": folder " + parent.string() + " does not exist";
  return {};
}

// The options that choose how compositing runs, shared by the commands that composite.
struct CompositingChoice {
  std::string method = "bsbrc";
  std::string remainder = "telescope";
  std::vector<int> radix;
  std::string wire = "native";
  std::string parts = "auto";
};

inline void add_compositing_options(CLI::App* sub, CompositingChoice& choice) {
  sub->add_option("--method", choice.method, sortlast::method_choices())->capture_default_str();
  sub->add_option("--remainder", choice.remainder,
                  "how bs, bsi and bsir run on a process count that is not a power of two: telescope or fold")
      ->capture_default_str();
  sub->add_option("--radix", choice.radix, "radixk: the k of each round, multiplying to the number of ranks (default: from P)")
      ->delimiter(',')
      ->allow_extra_args(false);
  sub->add_option("--wire-format", choice.wire, "pixels on the wire: native, half or rgba8 (compositing stays in --format)")
      ->capture_default_str();
  sub->add_option("--parts", choice.parts,
                  "radixk and direct: which part of a round each rank keeps: fixed, content (the part its pixels "
                  "cover most, from the ranks' shared bounding rectangles) or auto (content unless the encoding "
                  "is full)")
      ->capture_default_str();
}

// The options that choose what is rendered and from where, shared by render and simulate.
struct ViewChoice {
  std::string volume = "ct-head";
  std::string transfer = "ct-skin";
  std::int64_t size = 768;
  double azimuth = 0, elevation = 0, zoom = 1;
  bool perspective = false;
};

inline void add_view_options(CLI::App* sub, ViewChoice& view) {
  sub->add_option("--volume", view.volume,
                  "ct-head, mri-head, brainsmall, cube[:N|:XxYxZ], sphere[:...], marschner-lobb[:...], or a "
                  ".nrrd/.nhdr/.nii/.nii.gz/.den file")
      ->capture_default_str();
  sub->add_option("--transfer", view.transfer, "transfer function: ct-skin, ct-bone, mri, cube, or a JSON file")
      ->capture_default_str();
  sub->add_option("--size", view.size, "image width and height in pixels")->capture_default_str();
  sub->add_option("--azimuth", view.azimuth, "degrees about the volume's z axis (0: the eye on +y looking along -y; 90: the eye on +x)")
      ->capture_default_str();
  sub->add_option("--elevation", view.elevation, "degrees above the xy plane")->capture_default_str();
  sub->add_option("--zoom", view.zoom, "magnification (1 fits the whole volume)")->capture_default_str();
  sub->add_flag("--perspective", view.perspective, "perspective instead of orthographic projection");
}

// Each registers a subcommand on `app` and writes its runner into `runner` when selected.
void add_composite_command(CLI::App& app, CommandRunner& runner);
void add_render_command(CLI::App& app, CommandRunner& runner);
void add_simulate_command(CLI::App& app, CommandRunner& runner);
#ifdef SORTLAST_WITH_VIEW
void add_view_command(CLI::App& app, CommandRunner& runner);
#endif

}  // namespace sortlast::app
