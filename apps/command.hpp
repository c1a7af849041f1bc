// Each subcommand of `sortlast` lives in its own file and registers itself here: it adds its
// options to the CLI11 app and returns the function that runs it once parsing succeeded.
#pragma once

#include <CLI/CLI.hpp>
#include <algorithm>
#include <charconv>
#include <deque>
#include <initializer_list>
#include <span>
#include <string_view>
#include <cmath>
#include <cstdint>
#include <type_traits>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "sortlast/api/translating.hpp"
#include "sortlast/comm/communicator.hpp"
#include "sortlast/image/pixel.hpp"
#include "sortlast/composite/method.hpp"
#include "sortlast/render/threads.hpp"
#include "sortlast/render/transfer_function.hpp"
#include "sortlast/sortlast.hpp"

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

// The rows of a settings table (sortlast.hpp's options_table, render.hpp's settings_table) as
// flags: --name with '-' for '_' (and --wire-format beside --wire). What was given is kept as
// text and applied after parsing, on every rank alike, by the table's own parser and checks.
class SettingFlags {
 public:
  // How --help names a value of `type`.
  static const char* type_name(api::SettingType type) {
    switch (type) {
      case api::SettingType::word: return "WORD";
      case api::SettingType::integer: return "INT";
      case api::SettingType::number: return "FLOAT";
      case api::SettingType::flag: return "";
      case api::SettingType::integers: return "INT,...";
      case api::SettingType::numbers: return "FLOAT,...";
    }
    return "TEXT";
  }
  // Adds a flag for each of `rows` but those named in `except`, showing the default that
  // `default_text(name)` gives.
  template <class DefaultText>
  void add(CLI::App* sub, std::span<const api::SettingInfo> rows, DefaultText default_text,
           std::initializer_list<std::string_view> except = {}) {
    for (const api::SettingInfo& info : rows) {
      if (std::find(except.begin(), except.end(), info.name) != except.end()) continue;
      Slot& slot = slots_.emplace_back();
      slot.name = std::string(info.name);
      slot.flag = "--" + slot.name;
      std::replace(slot.flag.begin(), slot.flag.end(), '_', '-');
      std::string names = slot.flag + (info.name == "wire"          ? ",--wire-format"
                                       : info.name == "clip_planes" ? ",--clip-plane"
                                                                    : "");
      std::string help(info.help);
      if (info.name == "method") help = "compositing method: " + method_choices();
      const std::string fallback = default_text(info.name);
      if (info.type == api::SettingType::flag) {
        if (fallback == "true") help += " (on by default; " + slot.flag + "=false turns it off)";
        slot.option = sub->add_flag(names, slot.text, help);
      } else {
        slot.option = sub->add_option(names, slot.text, help)->type_name(type_name(info.type));
        // A list given more than once is the lists one after the other (--clip-plane, twice).
        if (info.type == api::SettingType::numbers || info.type == api::SettingType::integers)
          slot.option->delimiter(',')->multi_option_policy(CLI::MultiOptionPolicy::Join);
        if (!fallback.empty()) slot.option->default_str(fallback);
      }
    }
  }
  // Calls set(name, text, flag) for each flag given, in the table's order.
  template <class Set>
  void apply(Set&& set) const {
    for (const Slot& slot : slots_)
      if (slot.option->count() > 0) set(slot.name, slot.text, slot.flag);
  }
  // Whether the flag of setting `name` was given.
  bool given(std::string_view name) const {
    for (const Slot& slot : slots_)
      if (slot.name == name) return slot.option->count() > 0;
    return false;
  }

 private:
  struct Slot {
    std::string name, flag, text;
    CLI::Option* option = nullptr;
  };
  std::deque<Slot> slots_;  // CLI11 keeps pointers to each text
};

// The compositing options of the table as flags, and their values once parsed.
struct CompositingChoice {
  api::Options options;
  SettingFlags flags;
  // The options with the given flags applied; throws api::Error naming the flag at fault.
  api::Options parsed() const {
    api::Options o = options;
    flags.apply([&](const std::string& name, const std::string& text, const std::string& flag) {
      api::set_option(o, name, text, flag);
    });
    return o;
  }
};

inline void add_compositing_options(CLI::App* sub, CompositingChoice& choice,
                                    std::initializer_list<std::string_view> except = {}) {
  const api::Options defaults;
  choice.flags.add(sub, api::options_table(), [defaults](std::string_view name) { return api::option_text(defaults, name); },
                   except);
}

// Composites `background` (one premultiplied value per channel of P, or none) behind every pixel.
template <class P>
void put_behind(std::span<P> pixels, const std::vector<double>& background) {
  if (background.empty()) return;
  using T = typename P::channel_type;
  P b{};
  for (int c = 0; c < P::channels; ++c) {
    const double v = background[static_cast<std::size_t>(c)];
    if constexpr (std::is_same_v<T, std::uint8_t>) b.c[c] = static_cast<T>(std::lround(v * 255));
    else b.c[c] = static_cast<T>(v);
  }
  for (P& p : pixels) p = over(p, b);
}

// The options that choose what is rendered and from where, shared by render and simulate.
struct ViewChoice {
  std::string volume = "ct-head";
  std::string transfer = "ct-skin";
  std::int64_t size = 768;
  double azimuth = 0, elevation = 0, zoom = 1;
  bool perspective = false;
};

// The help of --transfer: the presets, or a file.
inline std::string transfer_help() {
  std::string names;
  for (const std::string& p : transfer_presets()) names += p + ", ";
  return "transfer function: " + names + "or a JSON file";
}

inline void add_view_options(CLI::App* sub, ViewChoice& view) {
  sub->add_option("--volume", view.volume,
                  "ct-head, mri-head, brainsmall, cube[:N|:XxYxZ], sphere[:...], marschner-lobb[:...], or a "
                  ".vti, .mha/.mhd, file.h5:/dataset, .nrrd/.nhdr, .nii/.nii.gz or .den file")
      ->capture_default_str();
  sub->add_option("--transfer", view.transfer, transfer_help())
      ->capture_default_str();
  sub->add_option("--size", view.size, "image width and height in pixels")->capture_default_str();
  sub->add_option("--azimuth", view.azimuth, "degrees about the volume's z axis (0: the eye on +y looking along -y; 90: the eye on +x)")
      ->capture_default_str();
  sub->add_option("--elevation", view.elevation, "degrees above the xy plane")->capture_default_str();
  sub->add_option("--zoom", view.zoom, "magnification (1 fits the whole volume)")->capture_default_str();
  sub->add_flag("--perspective", view.perspective, "perspective instead of orthographic projection");
}

// The steps of --steps A:B[:S] (render and view): A, A + S, ... up to B (S defaults to 1). Throws
// std::invalid_argument naming the flag.
inline std::vector<std::int64_t> parse_steps(const std::string& text) {
  const std::string what = "--steps " + text + ": ";
  std::vector<std::int64_t> parts;
  std::size_t at = 0;
  while (true) {
    const std::size_t colon = text.find(':', at);
    const std::string item = text.substr(at, colon == std::string::npos ? std::string::npos : colon - at);
    std::int64_t v = 0;
    const auto [end, ec] = std::from_chars(item.data(), item.data() + item.size(), v);
    if (item.empty() || ec != std::errc{} || end != item.data() + item.size())
      throw std::invalid_argument(what + "takes A:B or A:B:S, integers");
    parts.push_back(v);
    if (colon == std::string::npos) break;
    at = colon + 1;
  }
  if (parts.size() < 2 || parts.size() > 3) throw std::invalid_argument(what + "takes A:B or A:B:S, integers");
  const std::int64_t a = parts[0], b = parts[1], step = parts.size() == 3 ? parts[2] : 1;
  if (a < 0 || b < a) throw std::invalid_argument(what + "needs 0 <= A <= B");
  if (step < 1) throw std::invalid_argument(what + "needs a step S >= 1");
  if ((b - a) / step + 1 > 1000000) throw std::invalid_argument(what + "names more than 1000000 steps");
  std::vector<std::int64_t> steps;
  for (std::int64_t k = a; k <= b; k += step) steps.push_back(k);
  return steps;
}

// Each registers a subcommand on `app` and writes its runner into `runner` when selected.
void add_composite_command(CLI::App& app, CommandRunner& runner);
void add_options_command(CLI::App& app, CommandRunner& runner);
void add_render_command(CLI::App& app, CommandRunner& runner);
void add_simulate_command(CLI::App& app, CommandRunner& runner);
#ifdef SORTLAST_WITH_VIEW
void add_view_command(CLI::App& app, CommandRunner& runner);
#endif

}  // namespace sortlast::app
