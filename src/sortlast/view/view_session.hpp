// `sortlast view` on every rank: the volume read once (each rank its own brick, through the
// library's Renderer), rank 0's ViewServer, and the frame loop that every rank runs. Each request
// rank 0 takes from the page reaches every rank in one broadcast; the ranks apply it, render and
// composite; rank 0 encodes the frame and sends it. Ranks waiting for the page sleep between
// tests of the broadcast instead of spinning. docs/viewer.md describes the loop and the protocol.
#pragma once

#include <mpi.h>

#include <chrono>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "sortlast/render.hpp"

namespace sortlast::view {

struct SessionOptions {
  std::string volume = "ct-head";  // as `sortlast render --volume` (unused when step_volumes is given)
  std::string array;               // a .vti file's point data array (empty: its active scalars, else its first)
  // A time series: its step numbers and the file of each (the page's step slider); empty: one volume.
  std::vector<std::int64_t> steps;
  std::vector<std::string> step_volumes;
  std::string data_dir;            // of the named volumes; empty: $SORTLAST_DATA, else the source tree's
  std::string transfer = "ct-skin";  // a preset or a JSON file, as `sortlast render --transfer`
  std::string bind = "127.0.0.1";
  std::uint16_t port = 8080;       // 0: any free port
  std::int64_t width = 768, height = 768;  // the size the ranks start with (the page asks for its own)
  api::RenderSettings settings;     // every setting of the table at start (its size and transfer
                                   // function are the fields above); the page changes them later
  int histogram_bins = 256;
  std::chrono::microseconds poll{2000};  // how often a waiting rank tests for the next request
};

// While one lives, SIGINT and SIGTERM set a flag instead of ending the process (the previous
// handlers come back when it goes). One at a time.
class StopSignals {
 public:
  StopSignals();
  ~StopSignals();
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;
  // Whether SIGINT or SIGTERM arrived since it was made.
  bool requested() const;
};

// Serves the volume of `options` collectively over `comm` until `stop_requested()` turns true on
// any rank (every rank asks its own; a rank other than 0 tells rank 0, which broadcasts the
// stop). A series starts at its first step; the page's step message makes every rank read
// another (each its brick), and the next step's read is started meanwhile. Rank 0 prints "sortlast view: open URL" on stdout once the page can be loaded, and a
// warning on stderr when bound beyond loopback. Returns 0 once stopped; 1 on every rank, after the
// lowest failing rank printed "sortlast: error: ..." on stderr, when setting up failed (a volume,
// transfer function, method or size refused, an address or port that cannot be listened on).
int run_view_session(MPI_Comm comm, const SessionOptions& options, const std::function<bool()>& stop_requested);

}  // namespace sortlast::view
