// A stand-in for the ranks: the frame loop rank 0 will run (next_request, render, send_frame),
// with a synthetic picture in place of ray casting and compositing, for the server's tests and
// the demo server.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <vector>

#include "sortlast/view/view_server.hpp"

namespace sortlast::view {

// A setup as `sortlast view` would give: a made-up volume of values 0..255 over bounds 0..63,
// 0..39, 0..23, its histogram, three presets and a series of five steps (10, 20, ..., 50).
ViewSetup synthetic_setup();

// An RGB picture of `width` x `height` that changes with every camera parameter, with the
// transfer function's colours (a disc over stripes) and with the step (the stripes' phase), rows
// top first. Columns outside [x_lo, x_hi] (fractions of the width) are black, as an x clip box
// seen from azimuth 0 would leave them.
std::vector<std::uint8_t> synthetic_picture(const api::View& camera, const std::vector<TransferPoint>& transfer,
                                            std::int64_t width, std::int64_t height, std::int64_t step = 0,
                                            double x_lo = 0, double x_hi = 1);

// What the stand-in loop measured.
struct LoopRecord {
  std::atomic<std::int64_t> frames{0}, transfers{0}, settings{0}, steps{0};
  std::atomic<double> longest_send_seconds{0};  // the longest send_frame call
};

// Serves `server` until it stops: takes each request, applies its settings and transfer
// function, its step and clip box, renders the picture (waiting `render_time` as if the ranks were busy) and sends it.
void serve_synthetic_frames(ViewServer& server, const ViewSetup& setup, std::chrono::milliseconds render_time,
                            LoopRecord& record);

}  // namespace sortlast::view
