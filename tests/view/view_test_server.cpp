// The viewer's server with the synthetic frame loop in place of the ranks, to open the page in
// a browser without MPI (tests/view/test_view_browser.py drives it):
//   view_test_server [--port N] [--bind ADDRESS] [--render-ms N]
// Prints "sortlast view: open URL" and serves until SIGINT or SIGTERM.
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <string>
#include <thread>

#include <pthread.h>

#include "synthetic_frames.hpp"

int main(int argc, char** argv) {
  using namespace sortlast::view;
  ServerOptions options;
  int render_ms = 20;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (i + 1 < argc && arg == "--port") options.port = static_cast<std::uint16_t>(std::atoi(argv[++i]));
    else if (i + 1 < argc && arg == "--bind") options.bind = argv[++i];
    else if (i + 1 < argc && arg == "--render-ms") render_ms = std::atoi(argv[++i]);
    else {
      std::fprintf(stderr, "view_test_server: unknown argument %s\n", argv[i]);
      return 2;
    }
  }
  // The signals wait for the thread below; the server's and the loop's threads never see them.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  try {
    const ViewSetup setup = synthetic_setup();
    ViewServer server(options, setup);
    if (!is_loopback_address(options.bind))
      std::fprintf(stderr, "sortlast view: warning: listening on %s, beyond this machine; the token is all that "
                           "guards the page\n", options.bind.c_str());
    std::printf("sortlast view: open %s\n", server.url().c_str());
    std::fflush(stdout);
    std::thread stopper([&] {
      int signal = 0;
      sigwait(&signals, &signal);
      server.stop();
    });
    LoopRecord record;
    serve_synthetic_frames(server, setup, std::chrono::milliseconds(render_ms), record);
    stopper.join();
    const ViewStatistics s = server.statistics();
    std::printf("view_test_server: %lld frames sent, %lld superseded, %lld dropped, latency %.1f ms (mean of %lld)\n",
                static_cast<long long>(s.frames_sent), static_cast<long long>(s.frames_superseded),
                static_cast<long long>(s.frames_dropped), s.mean_latency_ms, static_cast<long long>(s.latency_reports));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "view_test_server: %s\n", e.what());
    return 1;
  }
  return 0;
}
