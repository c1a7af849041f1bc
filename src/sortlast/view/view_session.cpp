#include "sortlast/view/view_session.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <optional>
#include <span>
#include <stdexcept>
#include <vector>

#include <nlohmann/json.hpp>

#include "sortlast/comm/mpi_comm.hpp"
#include "sortlast/composite/compositor.hpp"
#include "sortlast/composite/method.hpp"
#include "sortlast/io/image_io.hpp"
#include "sortlast/render.hpp"
#include "sortlast/render/raycast.hpp"
#include "sortlast/render/paraview_preset.hpp"
#include "sortlast/render/transfer_function.hpp"
#include "sortlast/view/transfer_points.hpp"
#include "sortlast/view/view_server.hpp"

namespace sortlast::view {
namespace {

// ---- signals --------------------------------------------------------------------------------

volatile std::sig_atomic_t g_stop_signal = 0;
struct sigaction g_previous_int {}, g_previous_term {};

extern "C" void note_stop_signal(int signal) { g_stop_signal = signal; }

// ---- the ranks' control messages ------------------------------------------------------------

// Each rank other than 0 sends rank 0 exactly one message with this tag on the session's own
// communicator: when a signal reached it first (so that rank 0 broadcasts the stop), else on its
// way out. Rank 0 posts the receives at start and completes them all at the end.
constexpr int kStopTag = 0x5653;
constexpr char kStopText[] = "stop";

Bytes bytes_of(std::string_view text) {
  Bytes b(text.size());
  std::memcpy(b.data(), text.data(), text.size());
  return b;
}

std::string text_of(const Bytes& b) { return std::string(reinterpret_cast<const char*>(b.data()), b.size()); }

// ---- the Renderer's per-request settings ----------------------------------------------------

// The one place that names the Renderer's collective setters of size and settings.
void use_size(api::Renderer& renderer, std::int64_t width, std::int64_t height) {
  if (renderer.width() != width || renderer.height() != height) renderer.set_size(width, height);
}
void use_settings(api::Renderer& renderer, const SettingsRequest& request) {
  api::RenderSettings next = renderer.settings();
  for (const auto& [name, text] : request.values) api::set_setting(next, name, text);
  renderer.set_settings(next);
}

// ---- transfer functions ---------------------------------------------------------------------

// The JSON text of `base` (a transfer function's JSON) with both curves replaced by `points` in
// the volume's units; its shading and opacity unit are kept (as with_transfer_points does).
std::string with_points_text(const std::string& base, const std::vector<TransferPoint>& points) {
  nlohmann::json j = nlohmann::json::parse(base);
  if (is_paraview_preset_text(base)) {  // an imported ParaView preset: only its name and NaN colour stay
    const TransferFunction tf = parse_transfer_function(base, "the transfer function");
    j = {{"name", tf.name}};
    if (tf.nan_color) j["nan_color"] = *tf.nan_color;
  }
  nlohmann::json opacity = nlohmann::json::array(), color = nlohmann::json::array();
  for (const TransferPoint& p : points) {
    opacity.push_back({p.value, p.opacity});
    color.push_back({p.value, p.r, p.g, p.b});
  }
  j["domain"] = "value";
  j["opacity"] = opacity;
  j["color"] = color;
  j.erase("intensity");
  return j.dump();
}

bool is_preset(const std::string& name) {
  for (const std::string& p : transfer_presets())
    if (p == name) return true;
  return false;
}

// The end of the page's gradient-magnitude axis for values [lo, hi] on voxels of `spacing`: the
// steepest gradient a one-voxel step can make, the whole range over the smallest spacing (central
// differences over a sharp edge stay below it); 1 for a volume of one value.
double gradient_axis_end(double lo, double hi, const std::array<double, 3>& spacing) {
  const double smallest = std::min({spacing[0], spacing[1], spacing[2]});
  const double end = smallest > 0 ? (hi - lo) / smallest : 0;
  return std::isfinite(end) && end > 0 ? end : 1;
}

// The compositing methods that run on `ranks` ranks, canonical names; the same on every rank.
std::vector<std::string> runnable_methods(int ranks, std::int64_t width, std::int64_t height) {
  std::vector<std::string> names;
  for (const std::string& name : all_method_names()) {
    const std::string error = attempt([&] {
      CompositeOptions options;
      options.method = parse_method(name);
      (void)plan_for(options, ranks, 0, width, height, PixelFormat::rgba32);
    });
    if (error.empty()) names.push_back(name);
  }
  return names;
}

// ---- the loop -------------------------------------------------------------------------------

class Session {
 public:
  Session(MPI_Comm base, const SessionOptions& options, const std::function<bool()>& stop_requested)
      : base_(base), options_(options), stop_requested_(stop_requested), comm_(make_communicator(base)),
        rank_(comm_->rank()), ranks_(comm_->size()) {}

  int run() {
    if (!set_up()) return 1;
    serve();
    finish();
    return 0;
  }

 private:
  // Reads the volume, agrees on the rules and the transfer function, starts rank 0's server.
  // False on every rank (after one line on stderr) when any step fails.
  bool set_up() {
    std::string error = attempt([&] {
      if (options_.width < kMinImageSide || options_.width > kMaxImageSide || options_.height < kMinImageSide ||
          options_.height > kMaxImageSide)
        throw std::invalid_argument("--size " + std::to_string(options_.width) + "x" + std::to_string(options_.height) +
                                    " is not in " + std::to_string(kMinImageSide) + ".." +
                                    std::to_string(kMaxImageSide) + " each way");
      (void)parse_method(options_.settings.method);
    });
    if (any_rank_failed(*comm_, error)) return false;

    // Every rank reads its brick once; the Renderer's errors are the same on every rank.
    api::RenderSettings settings = options_.settings;
    settings.width = options_.width;
    settings.height = options_.height;
    settings.transfer = options_.transfer;
    error = attempt([&] {
      // The page orbits about z (a horizontal drag turns the azimuth), mostly within 30 degrees
      // of elevation: with split "views" the bricks are cut for that.
      const std::array<double, 3> along = settings.split == "views" ? std::array<double, 3>{1, 1, 0.5}
                                                                    : std::array<double, 3>{0, 0, 0};
      if (options_.step_volumes.size() != options_.steps.size())
        throw std::invalid_argument("a series needs one file per step");
      const std::string& first = options_.step_volumes.empty() ? options_.volume : options_.step_volumes.front();
      renderer_.emplace(base_, api::VolumeSource{first, options_.data_dir, along, options_.array}, settings);
      histogram_ = renderer_->histogram(options_.histogram_bins);
    });
    if (any_rank_failed(*comm_, error)) return false;
    prefetch_after(0);

    // The transfer function's text, which the Renderer read and accepted on rank 0, for every
    // rank to edit with the page's points.
    Bytes text;
    error = attempt([&] {
      if (rank_ != 0) return;
      const std::string& spec = options_.transfer;
      text = bytes_of(spec.find('{') != std::string::npos ? spec : transfer_function_text(spec));
    });
    if (any_rank_failed(*comm_, error)) return false;
    comm_->broadcast(text, 0);
    transfer_text_ = text_of(text);

    rules_ = MessageRules{runnable_methods(ranks_, options_.width, options_.height), transfer_presets(),
                          kMaxRenderThreads, static_cast<std::int64_t>(options_.steps.size())};
    error = attempt([&] {
      const auto& m = rules_.methods;
      if (std::find(m.begin(), m.end(), method_name(parse_method(options_.settings.method))) == m.end())
        throw std::invalid_argument("--method " + options_.settings.method + " does not run on " + std::to_string(ranks_) +
                                    " ranks");
      if (rank_ == 0) start_server();
    });
    if (any_rank_failed(*comm_, error)) return false;
    if (rank_ == 0) {
      if (!is_loopback_address(options_.bind))
        std::fprintf(stderr,
                     "sortlast view: warning: listening on %s, beyond this machine: anyone who can reach it and "
                     "learns the token can drive the ranks\n",
                     options_.bind.c_str());
      std::printf("sortlast view: open %s\n", server_->url().c_str());
      std::fflush(stdout);
      std::fflush(stderr);
    }
    return true;
  }

  void start_server() {
    ViewSetup setup;
    setup.volume = options_.volume;
    setup.value_min = histogram_.min;
    setup.value_max = histogram_.max;
    setup.histogram.assign(histogram_.counts.begin(), histogram_.counts.end());
    setup.bounds = renderer_->bounds();
    setup.gradient_max = gradient_axis_end(histogram_.min, histogram_.max, renderer_->spacing());
    setup.steps = options_.steps;
    setup.presets = page_presets(histogram_.min, histogram_.max);
    if (is_preset(options_.transfer)) {
      setup.transfer.preset = options_.transfer;
    } else {
      const TransferFunction tf = parse_transfer_function(transfer_text_, "--transfer " + options_.transfer);
      setup.transfer.points = transfer_points(tf, histogram_.min, histogram_.max);
    }
    setup.methods = rules_.methods;
    setup.method = method_name(parse_method(options_.settings.method));
    setup.settings = renderer_->settings();
    setup.threads = renderer_->threads();
    setup.max_threads = rules_.max_threads;
    setup.ranks = ranks_;
    setup.width = options_.width;
    setup.height = options_.height;
    ServerOptions server;
    server.bind = options_.bind;
    server.port = options_.port;
    server_.emplace(server, std::move(setup));
  }

  // Rank 0's next text for the ranks: a request, or "stop" once a signal reached any rank.
  std::string next_text() {
    for (;;) {
      if (stop_requested_() || server_->stopped()) return kStopText;
      if (!stop_receives_.empty() && comm_->test_any(stop_receives_).index != Communicator::kNoneCompleted)
        return kStopText;
      if (const auto request = server_->next_request(std::chrono::milliseconds(20)))
        return frame_request_text(*request);
    }
  }

  // A rank other than 0 whose signal came first tells rank 0 (once).
  void tell_rank_zero() {
    if (told_ || rank_ == 0) return;
    told_ = true;
    stop_send_ = comm_->post_send(0, std::span(&stop_byte_, 1), kStopTag);
  }

  void serve() {
    if (rank_ == 0) {
      stop_buffers_.assign(static_cast<std::size_t>(ranks_ - 1), std::byte{0});
      for (int r = 1; r < ranks_; ++r)
        stop_receives_.push_back(
            comm_->post_receive(r, std::span(&stop_buffers_[static_cast<std::size_t>(r - 1)], 1), kStopTag));
    }
    for (;;) {
      Bytes text;
      if (rank_ == 0) text = bytes_of(next_text());
      comm_->broadcast_waiting(text, 0, options_.poll, [&] {
        if (stop_requested_()) tell_rank_zero();
      });
      const std::string request = text_of(text);
      if (request == kStopText) return;
      handle(frame_request_from_text(request, rules_));
    }
  }

  // Starts this rank's read of the step after `index`, if there is one, for the step message
  // that playing forward sends next. Only a hint: a failing read shows at that set_volume.
  void prefetch_after(std::int64_t index) {
    const auto next = static_cast<std::size_t>(index + 1);
    if (next >= options_.step_volumes.size()) return;
    (void)attempt([&] { renderer_->prefetch_volume(options_.step_volumes[next]); });
  }

  // Every rank reads its brick of step `index` (collective); rank 0 tells the page when a rank
  // could not, and the ranks keep the volume they had.
  void use_step(std::int64_t index) {
    const std::string error =
        attempt([&] { renderer_->set_volume(options_.step_volumes.at(static_cast<std::size_t>(index))); });
    if (!error.empty() && rank_ == 0)
      server_->send_error("step " + std::to_string(options_.steps.at(static_cast<std::size_t>(index))) + ": " + error);
    prefetch_after(index);
  }

  // Applies one request on every rank alike; rank 0 sends the frame, or the error that refused it.
  void handle(const FrameRequest& request) {
    api::Renderer& r = *renderer_;
    if (request.step) use_step(request.step->index);
    const std::string error = attempt([&] {
      if (request.settings) {
        use_settings(r, *request.settings);
      }
      if (request.transfer) {
        if (!request.transfer->preset.empty()) {
          r.set_transfer(request.transfer->preset);
          transfer_text_ = transfer_function_text(request.transfer->preset);
        } else {
          const std::string text = with_points_text(transfer_text_, request.transfer->points);
          r.set_transfer(text);
          transfer_text_ = text;
        }
      }
      if (!request.render) return;
      const RenderRequest& render = *request.render;
      use_size(r, render.render_width(), render.render_height());
      const api::View& c = render.camera;
      const api::RenderedFrame frame = r.render(api::View{c.azimuth, c.elevation, c.zoom, c.perspective});
      if (rank_ != 0) return;
      const std::span<const RGBA32> pixels(reinterpret_cast<const RGBA32*>(frame.pixels.data()),
                                           frame.pixels.size() / 4);
      const std::vector<std::uint8_t> rgb = display_rgb(pixels);
      server_->send_frame(render, PixelView{rgb.data(), frame.width, frame.height, 3},
                          FrameStats{r.stats().t_render, r.stats().t_composite, r.stats().t_frame});
    });
    if (!error.empty() && rank_ == 0)
      server_->send_error(error, request.render ? std::optional(request.render->id) : std::nullopt);
  }

  // Every rank other than 0 has sent its one message to rank 0, which receives them all.
  void finish() {
    if (rank_ == 0) {
      server_->stop();
      comm_->wait_all(stop_receives_);
    } else {
      tell_rank_zero();
      comm_->wait_all(std::span(&stop_send_, 1));
    }
  }

  MPI_Comm base_;
  SessionOptions options_;
  std::function<bool()> stop_requested_;
  std::unique_ptr<Communicator> comm_;
  int rank_ = 0, ranks_ = 1;
  std::optional<api::Renderer> renderer_;
  api::ValueHistogram histogram_;
  std::string transfer_text_;  // the JSON of the transfer function the ranks use now
  MessageRules rules_;
  std::optional<ViewServer> server_;  // rank 0's
  std::vector<Communicator::RequestHandle> stop_receives_;  // rank 0's, one per other rank
  std::vector<std::byte> stop_buffers_;
  Communicator::RequestHandle stop_send_ = Communicator::kNoRequest;
  std::byte stop_byte_{1};
  bool told_ = false;
};

}  // namespace

StopSignals::StopSignals() {
  g_stop_signal = 0;
  struct sigaction action {};
  action.sa_handler = note_stop_signal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESTART;
  sigaction(SIGINT, &action, &g_previous_int);
  sigaction(SIGTERM, &action, &g_previous_term);
}

StopSignals::~StopSignals() {
  sigaction(SIGINT, &g_previous_int, nullptr);
  sigaction(SIGTERM, &g_previous_term, nullptr);
}

bool StopSignals::requested() const { return g_stop_signal != 0; }

int run_view_session(MPI_Comm comm, const SessionOptions& options, const std::function<bool()>& stop_requested) {
  return Session(comm, options, stop_requested).run();
}

}  // namespace sortlast::view
