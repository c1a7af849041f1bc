// Each subcommand of `sortlast` lives in its own file and registers itself here: it adds its
// options to the CLI11 app and returns the function that runs it once parsing succeeded.
#pragma once

#include <CLI/CLI.hpp>
#include <exception>
#include <filesystem>
#include <functional>
#include <string>

#include "sortlast/comm/communicator.hpp"

namespace sortlast::app {

// Runs a parsed subcommand on every rank; returns the process exit code.
using CommandRunner = std::function<int(Communicator&)>;

// Runs `step` and turns an exception into an error message; returns "" on success. Used before
// any_rank_failed(), so that a failure on some ranks becomes one agreed exit on all of them.
template <class F>
std::string attempt(F&& step) {
  try {
    step();
    return {};
  } catch (const std::exception& e) {
    return e.what();
  }
}

// "" when `path` is empty or its folder exists; otherwise the error line naming `option`.
inline std::string check_output_folder(const std::string& path, const char* option) {
  if (path.empty()) return {};
  const std::filesystem::path parent = std::filesystem::absolute(path).parent_path();
  if (!std::filesystem::is_directory(parent))
    return std::string(option) + " " + path + ": folder " + parent.string() + " does not exist";
  return {};
}

// Each registers a subcommand on `app` and writes its runner into `runner` when selected.
void add_composite_command(CLI::App& app, CommandRunner& runner);
void add_render_command(CLI::App& app, CommandRunner& runner);
void add_simulate_command(CLI::App& app, CommandRunner& runner);

}  // namespace sortlast::app
