// Rank 0's side of `sortlast view`: an HTTP and WebSocket server (Boost.Beast, on its own
// thread) that serves the page, checks the token and the Origin, validates the page's messages
// and leaves them in a one-slot mailbox that the frame loop polls; the loop hands back frames,
// which are encoded and sent without ever waiting for the page. Protocol: docs/viewer.md.
// One page at a time: a new WebSocket replaces the old one, which is closed with code 4001.
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "sortlast/view/frame_image.hpp"
#include "sortlast/view/messages.hpp"

namespace sortlast::view {

// A named transfer function as the page edits it.
struct TransferPreset {
  std::string name;
  std::vector<TransferPoint> points;
  bool normalized = false;  // the preset spans the value range (the points are over the data's), so
                            // the renderer rescales it to a `range` setting
};

// What the page is told when it connects ("hello" in docs/viewer.md).
struct ViewSetup {
  std::string volume;                  // its name, shown on the page
  double value_min = 0, value_max = 1;  // the volume's value range
  std::vector<double> histogram;       // voxel counts in equal bins over [value_min, value_max]
  std::array<double, 6> bounds{0, 1, 0, 1, 0, 1};  // x0, x1, y0, y1, z0, z1 in the data's coordinates
  double gradient_max = 1;             // the gradient opacity editor's axis: 0..this, value units per length
  std::vector<std::int64_t> steps;     // a time series' step numbers (empty: one volume)
  std::int64_t step = 0;               // the index in `steps` the ranks show
  std::vector<TransferPreset> presets;
  TransferRequest transfer;            // the transfer function at start (points, or a preset's name)
  std::vector<std::string> methods;    // the compositing methods the page may choose
  std::string method;
  int threads = 1, max_threads = 1;    // ray-casting threads per rank
  int ranks = 1;
  api::RenderSettings settings;        // the settings at start: the page's settings panel
  api::View camera;                   // the view at start, unless the page's URL names one
  std::int64_t width = 512, height = 512;
};

struct ServerOptions {
  std::string bind = "127.0.0.1";  // an IPv4 or IPv6 address
  std::uint16_t port = 0;          // 0: any free port
  std::string token;               // empty: a new random one (make_token)
  std::size_t max_queued_frames = 2;  // per page; older unsent frames are dropped beyond this
};

// What the server counted since it started.
struct ViewStatistics {
  std::int64_t frames_sent = 0;        // handed to the socket
  std::int64_t frames_superseded = 0;  // renders replaced in the mailbox before they started
  std::int64_t frames_dropped = 0;     // encoded frames dropped for a page that reads slowly or left
  std::int64_t bytes_sent = 0;         // image bytes handed to the socket
  std::int64_t messages_refused = 0;   // answered with an error
  std::int64_t pages_connected = 0;    // WebSockets accepted
  std::int64_t latency_reports = 0;
  double last_latency_ms = 0, mean_latency_ms = 0;  // the page's input-to-image latency
};

// A token of 128 random bits from std::random_device as 22 URL-safe characters (A-Z a-z 0-9 - _).
std::string make_token();

// Whether `address` is a loopback address (127.0.0.0/8, ::1); false when it is no address.
bool is_loopback_address(const std::string& address);

class ViewServer {
 public:
  // Listens on options.bind:options.port and starts serving on a thread of its own. Throws
  // std::runtime_error "cannot listen on ADDRESS:PORT: reason" (or naming a bad address) on failure.
  ViewServer(const ServerOptions& options, ViewSetup setup);
  // stop(), then waits for the server's thread.
  ~ViewServer();
  ViewServer(const ViewServer&) = delete;
  ViewServer& operator=(const ViewServer&) = delete;

  std::uint16_t port() const;  // the real port, also when options.port was 0
  const std::string& token() const;
  // The page's address with its token: http://HOST:PORT/?token=T (HOST the bind address, this
  // machine's host name when bound to every address).
  std::string url() const;
  // What the page may choose, as the ranks validate the broadcast request with.
  const MessageRules& rules() const;

  // The next thing the frame loop should do, waiting up to `timeout`: nullopt on timeout and,
  // immediately, once stopped. Called by one thread, the frame loop's. The settings and transfer
  // function handed out are taken to be in use from then on (the next page's hello says so).
  std::optional<FrameRequest> next_request(std::chrono::milliseconds timeout);

  // Encodes `image`, the frame `request` asked for (JPEG for previews, PNG for full frames) on
  // the calling thread, and queues it for the page without waiting; dropped when the page that
  // asked has gone. Throws std::invalid_argument for a malformed image.
  void send_frame(const RenderRequest& request, const PixelView& image, const FrameStats& stats);
  // Tells the page that the ranks refused a request (for example a view the bricks cannot
  // order); `id` names the render when there is one.
  void send_error(const std::string& message, std::optional<std::int64_t> id = std::nullopt);

  // Closes every connection and the listening socket and ends the server's thread within a
  // fraction of a second; next_request returns nullopt from then on. Idempotent; any thread
  // (not a signal handler).
  void stop();
  bool stopped() const;

  ViewStatistics statistics() const;

 private:
  class Core;
  std::unique_ptr<Core> core_;
};

}  // namespace sortlast::view
