// The viewer's protocol (docs/viewer.md): the page's JSON messages, validated before anything
// reaches the ranks, and the server's JSON answers. Pure functions, no sockets.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include <nlohmann/json.hpp>

#include "sortlast/render.hpp"

namespace sortlast::view {

// The largest message the page may send; a longer one is answered with an error.
inline constexpr std::size_t kMaxClientMessageBytes = 64 * 1024;
inline constexpr std::int64_t kMinImageSide = 16, kMaxImageSide = 4096;
inline constexpr std::size_t kMaxTransferPoints = 256;
inline constexpr double kMaxZoom = 100;
// The largest id: 2^53 - 1, the largest integer a JavaScript number holds exactly.
inline constexpr std::int64_t kMaxRequestId = (std::int64_t{1} << 53) - 1;

enum class Quality { preview, full };  // preview: reduced resolution (half by default), JPEG; full: PNG
std::string_view quality_name(Quality quality);


// A preview's resolution over the displayed one: by default, and the range a client may ask for.
constexpr double kDefaultPreviewScale = 0.5, kMinPreviewScale = 0.25, kMaxPreviewScale = 1.0;

// {"type": "render", ...}: one frame of `width` x `height` displayed pixels.
struct RenderRequest {
  std::int64_t id = 0;
  api::View camera;
  std::int64_t width = 0, height = 0;
  Quality quality = Quality::full;
  double scale = kDefaultPreviewScale;  // a preview's side over the displayed side

  // The pixels the ranks render: the displayed size for full frames, `scale` of it (rounded, at
  // least kMinImageSide) for previews.
  std::int64_t render_width() const;
  std::int64_t render_height() const;
  bool operator==(const RenderRequest&) const = default;
};

// One control point of the page's transfer function: at `value` (the volume's units), colour
// r, g, b and opacity, each in [0, 1].
struct TransferPoint {
  double value = 0, r = 0, g = 0, b = 0, opacity = 0;
  bool operator==(const TransferPoint&) const = default;
};

// {"type": "transfer", ...}: either the points (increasing values) or a preset's name.
struct TransferRequest {
  std::vector<TransferPoint> points;
  std::string preset;  // empty when points are given
  bool operator==(const TransferRequest&) const = default;
};

// {"type": "settings", ...}: settings of the Renderer's table (api::settings_table) that may
// change between frames, by name, each in the JSON type of its row (a word as a string, a flag as
// a boolean, a list as an array); at least one. `values` holds them as set_setting's text.
struct SettingsRequest {
  std::vector<std::pair<std::string, std::string>> values;
  bool operator==(const SettingsRequest&) const = default;
};

// {"type": "latency", ...}: the page's time from an input event to the frame `id` drawn.
struct LatencyReport {
  std::int64_t id = 0;
  double milliseconds = 0;
  bool operator==(const LatencyReport&) const = default;
};

// {"type": "step", "index": k}: step k (0-based, of hello.steps) of a time series from the next
// frame on.
struct StepRequest {
  std::int64_t index = 0;
  bool operator==(const StepRequest&) const = default;
};

using ClientMessage = std::variant<RenderRequest, TransferRequest, SettingsRequest, LatencyReport, StepRequest>;

// What the page may choose from: names it may send (an empty list allows none) and the
// largest thread count.
struct MessageRules {
  std::vector<std::string> methods;
  std::vector<std::string> presets;
  int max_threads = 1;
  std::int64_t steps = 0;  // the time series' steps (0: no series, a step message is refused)
};

// A parsed message, or the one-line reason it was refused.
struct ParsedMessage {
  std::optional<ClientMessage> message;
  std::string error;  // empty when message is set
};

// Parses and validates one text message from the page against `rules`: every field's type and
// range, no unknown or missing field, at most kMaxClientMessageBytes. Never throws; a refused
// message gets an error naming the field at fault.
ParsedMessage parse_client_message(std::string_view text, const MessageRules& rules);

// The JSON text of `message` as the page would send it; parse_client_message reads it back
// equal (numbers round-trip exactly).
std::string client_message_text(const ClientMessage& message);

// What rank 0 hands the ranks' frame loop at once: a series' step, settings and a transfer
// function to apply (in this order) before rendering, and the frame to render; any part may be
// absent.
struct FrameRequest {
  std::optional<StepRequest> step;
  std::optional<SettingsRequest> settings;
  std::optional<TransferRequest> transfer;
  std::optional<RenderRequest> render;
  bool operator==(const FrameRequest&) const = default;
};

// The request as one text for a broadcast to the ranks, and back. frame_request_from_text
// throws std::invalid_argument naming the problem for a text frame_request_text did not make
// or that `rules` refuses.
std::string frame_request_text(const FrameRequest& request);
FrameRequest frame_request_from_text(std::string_view text, const MessageRules& rules);

// What the ranks measured of one frame, for the page's statistics.
struct FrameStats {
  double t_render = 0;     // seconds, the slowest rank's ray casting
  double t_composite = 0;  // seconds, the compositor's part
  double t_frame = 0;      // seconds, the whole frame on the ranks (render, composite), from a common start
};

// The server's messages (docs/viewer.md): the header before a frame's image bytes, and an error.
nlohmann::json frame_message(std::int64_t id, std::int64_t width, std::int64_t height, std::string_view format,
                             const FrameStats& stats, double t_encode, std::size_t bytes);
nlohmann::json error_message(std::string_view message, std::optional<std::int64_t> id = std::nullopt);

// The points as the JSON array [[value, r, g, b, opacity], ...].
nlohmann::json transfer_points_json(const std::vector<TransferPoint>& points);

}  // namespace sortlast::view
