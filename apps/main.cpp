// sortlast: the command-line front end. Parses on every rank (parsing is deterministic, so all
// ranks agree), lets rank 0 alone print help or parse errors, and runs the chosen subcommand.
#include <cstdio>
#include <exception>

#include "command.hpp"
#include "sortlast/comm/mpi_communicator.hpp"

int main(int argc, char** argv) {
  sortlast::MpiSession mpi(argc, argv);
  auto comm = sortlast::make_world_communicator();

  CLI::App app{"sortlast: sort-last parallel volume rendering and image compositing"};
  app.require_subcommand(1);
  sortlast::app::CommandRunner runner;
  sortlast::app::add_composite_command(app, runner);
  sortlast::app::add_options_command(app, runner);
  sortlast::app::add_render_command(app, runner);
  sortlast::app::add_simulate_command(app, runner);
#ifdef SORTLAST_WITH_VIEW
  sortlast::app::add_view_command(app, runner);
#endif

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (comm->rank() != 0) return e.get_exit_code();
    return app.exit(e);
  }
  try {
    return runner(*comm);
  } catch (const std::exception& e) {
    // A failure that escaped a command happened on this rank alone in the middle of collective
    // work: the other ranks may be waiting on it, so the whole job is ended.
    comm->abort(e.what(), 1);
  }
}
