#include "synthetic_frames.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <thread>

namespace sortlast::view {

ViewSetup synthetic_setup() {
  ViewSetup setup;
  setup.volume = "synthetic";
  setup.value_min = 0;
  setup.value_max = 255;
  for (int i = 0; i < 128; ++i) {  // a large peak of air, a smaller one of tissue, a tail of bone
    const double v = (i + 0.5) * 2;
    setup.histogram.push_back(1e5 * std::exp(-v / 8) + 2e4 * std::exp(-(v - 90) * (v - 90) / 300) +
                              3e3 * std::exp(-(v - 200) * (v - 200) / 900));
  }
  setup.presets = {
      {"ct-skin", {{0, 0, 0, 0, 0}, {60, 0.8, 0.5, 0.4, 0}, {90, 0.9, 0.6, 0.5, 0.3}, {255, 1, 0.9, 0.8, 0.4}}},
      {"ct-bone", {{0, 0, 0, 0, 0}, {150, 0.9, 0.9, 0.8, 0}, {200, 1, 1, 0.95, 0.8}, {255, 1, 1, 1, 1}}},
      {"gray", {{0, 0, 0, 0, 0}, {255, 1, 1, 1, 1}}},
  };
  setup.transfer.preset = "ct-skin";
  setup.methods = {"bs", "bsbr", "bsbrc", "bslc"};
  setup.method = "bsbrc";
  setup.threads = 1;
  setup.max_threads = 4;
  setup.ranks = 4;
  setup.bounds = {0, 63, 0, 39, 0, 23};
  setup.gradient_max = 255;
  setup.steps = {10, 20, 30, 40, 50};
  return setup;
}

std::vector<std::uint8_t> synthetic_picture(const api::View& camera, const std::vector<TransferPoint>& transfer,
                                            std::int64_t width, std::int64_t height, std::int64_t step,
                                            double x_lo, double x_hi) {
  TransferPoint strongest{};
  for (const auto& p : transfer)
    if (p.opacity >= strongest.opacity) strongest = p;
  const double az = camera.azimuth * std::numbers::pi / 180, el = camera.elevation * std::numbers::pi / 180;
  const double cx = 0.5 + 0.3 * std::sin(az), cy = 0.5 - 0.3 * std::sin(el);
  const double radius = 0.2 * camera.zoom * (camera.perspective ? 1.2 : 1);
  std::vector<std::uint8_t> rgb(static_cast<std::size_t>(width * height * 3));
  for (std::int64_t y = 0; y < height; ++y) {
    for (std::int64_t x = 0; x < width; ++x) {
      const double u = (static_cast<double>(x) + 0.5) / static_cast<double>(width);
      const double v = (static_cast<double>(y) + 0.5) / static_cast<double>(height);
      const double phase = 1.3 * static_cast<double>(step);
      const double stripe = 0.5 + 0.5 * std::sin(40 * (u * std::cos(az) + v * std::sin(az)) + phase);
      const double d = std::hypot(u - cx, v - cy) / radius;
      const double disc = d < 1 ? std::sqrt(1 - d * d) : 0;
      const double c[3] = {strongest.r, strongest.g, strongest.b};
      for (int k = 0; k < 3; ++k) {
        const double value = u < x_lo || u > x_hi ? 0 : 0.08 + 0.07 * stripe + disc * (0.2 + 0.8 * c[k]);
        rgb[static_cast<std::size_t>((y * width + x) * 3 + k)] =
            static_cast<std::uint8_t>(std::clamp(value, 0.0, 1.0) * 255 + 0.5);
      }
    }
  }
  return rgb;
}

void serve_synthetic_frames(ViewServer& server, const ViewSetup& setup, std::chrono::milliseconds render_time,
                            LoopRecord& record) {
  std::vector<TransferPoint> transfer = setup.presets.front().points;
  api::RenderSettings settings = setup.settings;
  std::int64_t step = setup.step;
  while (!server.stopped()) {
    const std::optional<FrameRequest> request = server.next_request(std::chrono::milliseconds(100));
    if (!request) continue;
    if (request->step) {
      ++record.steps;
      step = request->step->index;
    }
    if (request->settings) {
      ++record.settings;
      for (const auto& [name, text] : request->settings->values) api::set_setting(settings, name, text);
    }
    if (request->transfer) {
      ++record.transfers;
      if (!request->transfer->preset.empty()) {
        for (const auto& p : setup.presets)
          if (p.name == request->transfer->preset) transfer = p.points;
      } else {
        transfer = request->transfer->points;
      }
    }
    if (!request->render) continue;
    const RenderRequest& render = *request->render;
    const auto start = std::chrono::steady_clock::now();
    const std::int64_t w = render.render_width(), h = render.render_height();
    double x_lo = 0, x_hi = 1;  // the clip box's x extent over the bounds' x extent
    if (settings.clip_box.size() == 6) {
      const double x0 = setup.bounds[0], span = setup.bounds[1] - setup.bounds[0];
      x_lo = (settings.clip_box[0] - x0) / span;
      x_hi = (settings.clip_box[1] - x0) / span;
    }
    const std::vector<std::uint8_t> rgb = synthetic_picture(render.camera, transfer, w, h, step, x_lo, x_hi);
    std::this_thread::sleep_until(start + render_time);
    const double t_render = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const auto send_start = std::chrono::steady_clock::now();
    server.send_frame(render, PixelView{rgb.data(), w, h, 3}, FrameStats{t_render, 0.001});
    const double send = std::chrono::duration<double>(std::chrono::steady_clock::now() - send_start).count();
    if (send > record.longest_send_seconds) record.longest_send_seconds = send;
    ++record.frames;
  }
}

}  // namespace sortlast::view
