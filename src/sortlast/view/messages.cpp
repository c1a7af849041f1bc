#include "sortlast/view/messages.hpp"

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <stdexcept>

#include "sortlast/api/settings_json.hpp"

namespace sortlast::view {

namespace {

using nlohmann::json;

// Why a message is refused; caught in parse_client_message, never escapes this file.
struct Refusal {
  std::string message;
};

[[noreturn]] void refuse(std::string message) { throw Refusal{std::move(message)}; }

std::string type_name(const json& value) {
  if (value.is_number_integer() || value.is_number_unsigned()) return "an integer";
  if (value.is_number_float()) return "a number";
  if (value.is_object()) return "an object";
  if (value.is_array()) return "an array";
  if (value.is_string()) return "a string";
  if (value.is_boolean()) return "a boolean";
  return "null";
}

// Refuses `object` when it has a key outside `allowed`.
void only_fields(const json& object, std::string_view what, std::initializer_list<std::string_view> allowed) {
  for (const auto& [key, value] : object.items()) {
    if (std::find(allowed.begin(), allowed.end(), key) == allowed.end())
      refuse(std::string(what) + ": unknown field \"" + key + "\"");
  }
}

const json& field(const json& object, std::string_view what, const char* key) {
  const auto it = object.find(key);
  if (it == object.end()) refuse(std::string(what) + ": missing field \"" + key + "\"");
  return *it;
}

double finite_number(const json& value, const std::string& what) {
  if (!value.is_number()) refuse(what + " must be a number, not " + type_name(value));
  const double x = value.get<double>();
  if (!std::isfinite(x)) refuse(what + " must be finite");
  return x;
}

double number_in(const json& value, const std::string& what, double lo, double hi) {
  const double x = finite_number(value, what);
  if (x < lo || x > hi) refuse(what + " must be in [" + json(lo).dump() + ", " + json(hi).dump() + "], not " + json(x).dump());
  return x;
}

std::int64_t integer_in(const json& value, const std::string& what, std::int64_t lo, std::int64_t hi) {
  if (!value.is_number_integer() && !value.is_number_unsigned())
    refuse(what + " must be an integer, not " + type_name(value));
  if (value.is_number_unsigned() && value.get<std::uint64_t>() > static_cast<std::uint64_t>(hi))
    refuse(what + " must be in " + std::to_string(lo) + ".." + std::to_string(hi) + ", not " + value.dump());
  const auto x = value.get<std::int64_t>();
  if (x < lo || x > hi)
    refuse(what + " must be in " + std::to_string(lo) + ".." + std::to_string(hi) + ", not " + value.dump());
  return x;
}

const std::string& string_of(const json& value, const std::string& what) {
  if (!value.is_string()) refuse(what + " must be a string, not " + type_name(value));
  return value.get_ref<const std::string&>();
}

std::string one_of(const json& value, const std::string& what, const std::vector<std::string>& names) {
  const std::string& name = string_of(value, what);
  if (std::find(names.begin(), names.end(), name) == names.end()) {
    std::string list;
    for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
    refuse(what + " \"" + name.substr(0, 64) + "\" is not one of: " + (list.empty() ? "(none)" : list));
  }
  return name;
}

RenderRequest parse_render(const json& m) {
  only_fields(m, "render", {"type", "id", "camera", "size", "quality", "scale"});
  RenderRequest r;
  r.id = integer_in(field(m, "render", "id"), "render.id", 0, kMaxRequestId);
  const json& camera = field(m, "render", "camera");
  if (!camera.is_object()) refuse("render.camera must be an object, not " + type_name(camera));
  only_fields(camera, "render.camera", {"azimuth", "elevation", "zoom", "perspective"});
  r.camera.azimuth = finite_number(field(camera, "render.camera", "azimuth"), "render.camera.azimuth");
  r.camera.elevation = finite_number(field(camera, "render.camera", "elevation"), "render.camera.elevation");
  r.camera.zoom = finite_number(field(camera, "render.camera", "zoom"), "render.camera.zoom");
  if (r.camera.zoom <= 0 || r.camera.zoom > kMaxZoom)
    refuse("render.camera.zoom must be in (0, 100], not " + json(r.camera.zoom).dump());
  if (const auto p = camera.find("perspective"); p != camera.end()) {
    if (!p->is_boolean()) refuse("render.camera.perspective must be a boolean, not " + type_name(*p));
    r.camera.perspective = p->get<bool>();
  }
  const json& size = field(m, "render", "size");
  if (!size.is_array() || size.size() != 2) refuse("render.size must be an array [width, height]");
  r.width = integer_in(size[0], "render.size width", kMinImageSide, kMaxImageSide);
  r.height = integer_in(size[1], "render.size height", kMinImageSide, kMaxImageSide);
  const std::string quality = one_of(field(m, "render", "quality"), "render.quality", {"preview", "full"});
  r.quality = quality == "preview" ? Quality::preview : Quality::full;
  if (const auto scale = m.find("scale"); scale != m.end()) {
    if (r.quality != Quality::preview) refuse("render.scale is for previews only (a full frame is at its size)");
    r.scale = number_in(*scale, "render.scale", kMinPreviewScale, kMaxPreviewScale);
  }
  return r;
}

TransferRequest parse_transfer(const json& m, const MessageRules& rules) {
  only_fields(m, "transfer", {"type", "points", "preset"});
  const bool has_points = m.contains("points"), has_preset = m.contains("preset");
  if (has_points == has_preset) refuse("transfer: give either \"points\" or \"preset\"");
  TransferRequest t;
  if (has_preset) {
    t.preset = one_of(m["preset"], "transfer.preset", rules.presets);
    return t;
  }
  const json& points = m["points"];
  if (!points.is_array()) refuse("transfer.points must be an array, not " + type_name(points));
  if (points.empty() || points.size() > kMaxTransferPoints)
    refuse("transfer.points must hold 1 to 256 points, not " + std::to_string(points.size()));
  for (std::size_t i = 0; i < points.size(); ++i) {
    const std::string what = "transfer.points[" + std::to_string(i) + "]";
    const json& p = points[i];
    if (!p.is_array() || p.size() != 5) refuse(what + " must be [value, r, g, b, opacity]");
    TransferPoint point;
    point.value = finite_number(p[0], what + " value");
    point.r = number_in(p[1], what + " r", 0, 1);
    point.g = number_in(p[2], what + " g", 0, 1);
    point.b = number_in(p[3], what + " b", 0, 1);
    point.opacity = number_in(p[4], what + " opacity", 0, 1);
    if (!t.points.empty() && !(point.value > t.points.back().value))
      refuse(what + " value " + json(point.value).dump() + " must be greater than the previous point's");
    t.points.push_back(point);
  }
  return t;
}

SettingsRequest parse_settings(const json& m, const MessageRules& rules) {
  SettingsRequest s;
  for (const auto& [key, value] : m.items()) {
    if (key == "type") continue;
    const api::SettingInfo* info = nullptr;
    for (const api::SettingInfo& row : api::settings_table())
      if (row.name == key && row.per_frame && row.name != "shading") info = &row;
    if (info == nullptr) refuse("settings: unknown field \"" + key + "\"");
    std::string error;
    const std::string text = api::setting_text_of_json(*info, value, error);
    if (!error.empty()) refuse("settings." + error + ", not " + type_name(value));
    try {
      api::RenderSettings check;
      api::set_setting(check, key, text, "settings." + key);
    } catch (const api::Error& e) {
      refuse(e.what());
    }
    if (key == "method") one_of(value, "settings.method", rules.methods);
    if (key == "threads") integer_in(value, "settings.threads", 1, rules.max_threads);
    s.values.emplace_back(key, text);
  }
  if (s.values.empty()) refuse("settings: give at least one setting, such as \"method\" or \"threads\"");
  return s;
}

LatencyReport parse_latency(const json& m) {
  only_fields(m, "latency", {"type", "id", "ms"});
  LatencyReport l;
  l.id = integer_in(field(m, "latency", "id"), "latency.id", 0, kMaxRequestId);
  l.milliseconds = number_in(field(m, "latency", "ms"), "latency.ms", 0, 3.6e6);
  return l;
}

StepRequest parse_step(const json& m, const MessageRules& rules) {
  only_fields(m, "step", {"type", "index"});
  if (rules.steps < 1) refuse("step: the volume is not a time series (sortlast view --steps A:B)");
  return StepRequest{integer_in(field(m, "step", "index"), "step.index", 0, rules.steps - 1)};
}

ClientMessage parse_object(const json& m, const MessageRules& rules) {
  if (!m.is_object()) refuse("a message must be a JSON object, not " + type_name(m));
  const std::string type = one_of(field(m, "message", "type"), "message type", {"render", "transfer", "settings", "latency", "step"});
  if (type == "render") return parse_render(m);
  if (type == "transfer") return parse_transfer(m, rules);
  if (type == "settings") return parse_settings(m, rules);
  if (type == "step") return parse_step(m, rules);
  return parse_latency(m);
}

json camera_json(const api::View& c) {
  return {{"azimuth", c.azimuth}, {"elevation", c.elevation}, {"zoom", c.zoom}, {"perspective", c.perspective}};
}

json message_json(const ClientMessage& message) {
  return std::visit(
      [](const auto& m) -> json {
        using M = std::decay_t<decltype(m)>;
        if constexpr (std::is_same_v<M, RenderRequest>) {
          json j = {{"type", "render"}, {"id", m.id}, {"camera", camera_json(m.camera)},
                    {"size", {m.width, m.height}}, {"quality", quality_name(m.quality)}};
          if (m.quality == Quality::preview) j["scale"] = m.scale;
          return j;
        } else if constexpr (std::is_same_v<M, TransferRequest>) {
          if (!m.preset.empty()) return {{"type", "transfer"}, {"preset", m.preset}};
          return {{"type", "transfer"}, {"points", transfer_points_json(m.points)}};
        } else if constexpr (std::is_same_v<M, SettingsRequest>) {
          json j = {{"type", "settings"}};
          api::RenderSettings s;
          for (const auto& [name, text] : m.values) {
            api::set_setting(s, name, text);
            j[name] = api::setting_json(s, api::setting_info(name));
          }
          return j;
        } else if constexpr (std::is_same_v<M, StepRequest>) {
          return {{"type", "step"}, {"index", m.index}};
        } else {
          return {{"type", "latency"}, {"id", m.id}, {"ms", m.milliseconds}};
        }
      },
      message);
}

}  // namespace

namespace {
std::int64_t preview_side(std::int64_t side, double scale) {
  return std::max(kMinImageSide, static_cast<std::int64_t>(std::lround(static_cast<double>(side) * scale)));
}
}  // namespace

std::string_view quality_name(Quality quality) { return quality == Quality::preview ? "preview" : "full"; }

std::int64_t RenderRequest::render_width() const {
  return quality == Quality::preview ? preview_side(width, scale) : width;
}
std::int64_t RenderRequest::render_height() const {
  return quality == Quality::preview ? preview_side(height, scale) : height;
}

ParsedMessage parse_client_message(std::string_view text, const MessageRules& rules) {
  if (text.size() > kMaxClientMessageBytes)
    return {std::nullopt, "message of " + std::to_string(text.size()) + " bytes is over the 64 KiB limit"};
  const json m = json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (m.is_discarded()) return {std::nullopt, "malformed JSON"};
  try {
    return {parse_object(m, rules), {}};
  } catch (const Refusal& refusal) {
    return {std::nullopt, refusal.message};
  } catch (const std::exception& e) {  // nlohmann's, for a conversion the checks above missed
    return {std::nullopt, std::string("invalid message: ") + e.what()};
  }
}

std::string client_message_text(const ClientMessage& message) { return message_json(message).dump(); }

std::string frame_request_text(const FrameRequest& request) {
  json j = json::object();
  if (request.step) j["step"] = message_json(*request.step);
  if (request.settings) j["settings"] = message_json(*request.settings);
  if (request.transfer) j["transfer"] = message_json(*request.transfer);
  if (request.render) j["render"] = message_json(*request.render);
  return j.dump();
}

FrameRequest frame_request_from_text(std::string_view text, const MessageRules& rules) {
  const json j = json::parse(text, nullptr, false);
  if (j.is_discarded() || !j.is_object()) throw std::invalid_argument("frame request: malformed JSON");
  FrameRequest request;
  for (const auto& [key, value] : j.items()) {
    if (key != "step" && key != "settings" && key != "transfer" && key != "render")
      throw std::invalid_argument("frame request: unknown part \"" + key + "\"");
    ParsedMessage parsed = parse_client_message(value.dump(), rules);
    if (!parsed.message) throw std::invalid_argument("frame request: " + parsed.error);
    ClientMessage& m = *parsed.message;
    if (key == "step" && std::holds_alternative<StepRequest>(m)) request.step = std::get<StepRequest>(m);
    else if (key == "settings" && std::holds_alternative<SettingsRequest>(m)) request.settings = std::get<SettingsRequest>(m);
    else if (key == "transfer" && std::holds_alternative<TransferRequest>(m)) request.transfer = std::get<TransferRequest>(m);
    else if (key == "render" && std::holds_alternative<RenderRequest>(m)) request.render = std::get<RenderRequest>(m);
    else throw std::invalid_argument("frame request: part \"" + key + "\" holds another message type");
  }
  return request;
}

nlohmann::json frame_message(std::int64_t id, std::int64_t width, std::int64_t height, std::string_view format,
                             const FrameStats& stats, double t_encode, std::size_t bytes) {
  return {{"type", "frame"},         {"id", id},           {"width", width},       {"height", height},
          {"format", format},        {"t_render", stats.t_render}, {"t_composite", stats.t_composite}, {"t_frame", stats.t_frame},
          {"t_encode", t_encode},    {"bytes", bytes}};
}

nlohmann::json error_message(std::string_view message, std::optional<std::int64_t> id) {
  json j = {{"type", "error"}, {"message", message}};
  if (id) j["id"] = *id;
  return j;
}

nlohmann::json transfer_points_json(const std::vector<TransferPoint>& points) {
  json array = json::array();
  for (const auto& p : points) array.push_back({p.value, p.r, p.g, p.b, p.opacity});
  return array;
}

}  // namespace sortlast::view
