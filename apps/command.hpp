// Each subcommand of `sortlast` lives in its own file and registers itself here: it adds its
// options to the CLI11 app and returns the function that runs it once parsing succeeded.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>

#include "sortlast/comm/communicator.hpp"

namespace sortlast::app {

// Runs a parsed subcommand on every rank; returns the process exit code.
using CommandRunner = std::function<int(Communicator&)>;

// Each registers a subcommand on `app` and writes its runner into `runner` when selected.
void add_composite_command(CLI::App& app, CommandRunner& runner);
void add_render_command(CLI::App& app, CommandRunner& runner);
void add_simulate_command(CLI::App& app, CommandRunner& runner);

}  // namespace sortlast::app
