// parse_client_message: every field, type and range of the page's messages, unknown fields,
// oversize and malformed text; and the request's text for the broadcast to the ranks.
#include <gtest/gtest.h>

#include <string>

#include "sortlast/view/messages.hpp"
#include "sortlast/view/request_mailbox.hpp"

namespace sortlast::view {
namespace {

MessageRules test_rules() { return MessageRules{{"bs", "bsbrc"}, {"ct-skin", "ct-bone"}, 8}; }

const std::string kRender =
    R"({"type": "render", "id": 7, "camera": {"azimuth": 30, "elevation": -10.5, "zoom": 1.5,)"
    R"( "perspective": true}, "size": [640, 480], "quality": "preview"})";

// The error for `text`, failing the test when it is accepted.
std::string refusal(const std::string& text) {
  const ParsedMessage parsed = parse_client_message(text, test_rules());
  EXPECT_FALSE(parsed.message) << text;
  EXPECT_FALSE(parsed.error.empty()) << text;
  return parsed.error;
}

ClientMessage accepted(const std::string& text) {
  ParsedMessage parsed = parse_client_message(text, test_rules());
  EXPECT_TRUE(parsed.message) << text << ": " << parsed.error;
  if (parsed.message) return std::move(*parsed.message);
  return LatencyReport{};
}

// `kRender` with `from` replaced by `to` (which must occur).
std::string render_with(const std::string& from, const std::string& to) {
  std::string text = kRender;
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return text.replace(at, from.size(), to);
}

TEST(ParseRender, EveryField) {
  const auto message = accepted(kRender);
  ASSERT_TRUE(std::holds_alternative<RenderRequest>(message));
  const auto& r = std::get<RenderRequest>(message);
  EXPECT_EQ(r.id, 7);
  EXPECT_EQ(r.camera, (api::View{30, -10.5, 1.5, true}));
  EXPECT_EQ(r.width, 640);
  EXPECT_EQ(r.height, 480);
  EXPECT_EQ(r.quality, Quality::preview);
  EXPECT_EQ(r.render_width(), 320);
  EXPECT_EQ(r.render_height(), 240);
}

TEST(ParseRender, PerspectiveIsOptionalAndFullKeepsTheSize) {
  const auto r = std::get<RenderRequest>(accepted(render_with(R"(, "perspective": true)", "")));
  EXPECT_FALSE(r.camera.perspective);
  const auto full = std::get<RenderRequest>(accepted(render_with(R"("preview")", R"("full")")));
  EXPECT_EQ(full.quality, Quality::full);
  EXPECT_EQ(full.render_width(), 640);
  const auto small = std::get<RenderRequest>(accepted(render_with("[640, 480]", "[16, 20]")));
  EXPECT_EQ(small.render_width(), 16);  // half of 16 is below the smallest side
  EXPECT_EQ(small.render_height(), 16);
}

TEST(ParseRender, PreviewScale) {
  const auto quarter = std::get<RenderRequest>(accepted(render_with(R"("preview")", R"("preview", "scale": 0.25)")));
  EXPECT_EQ(quarter.scale, 0.25);
  EXPECT_EQ(quarter.render_width(), 160);
  EXPECT_EQ(quarter.render_height(), 120);
  const auto third = std::get<RenderRequest>(accepted(render_with(R"("preview")", R"("preview", "scale": 0.34)")));
  EXPECT_EQ(third.render_width(), 218);  // rounded: 640 * 0.34 = 217.6
  EXPECT_EQ(third.render_height(), 163);
  const auto whole = std::get<RenderRequest>(accepted(render_with(R"("preview")", R"("preview", "scale": 1)")));
  EXPECT_EQ(whole.render_width(), 640);
  for (const char* bad : {"0.2", "1.5", "0", "-0.5", R"("half")", "null"})
    EXPECT_NE(refusal(render_with(R"("preview")", std::string(R"("preview", "scale": )") + bad)).find("render.scale"),
              std::string::npos)
        << bad;
  EXPECT_NE(refusal(render_with(R"("preview")", R"("full", "scale": 0.5)")).find("previews only"), std::string::npos);
  // The scale travels to the ranks with the request.
  FrameRequest request;
  request.render = quarter;
  const FrameRequest back = frame_request_from_text(frame_request_text(request), test_rules());
  ASSERT_TRUE(back.render);
  EXPECT_EQ(back.render->scale, 0.25);
  EXPECT_EQ(*back.render, quarter);
}

TEST(ParseRender, Id) {
  EXPECT_NE(refusal(render_with(R"("id": 7)", R"("id": -1)")).find("render.id"), std::string::npos);
  EXPECT_NE(refusal(render_with(R"("id": 7)", R"("id": 1.5)")).find("integer"), std::string::npos);
  refusal(render_with(R"("id": 7)", R"("id": "7")"));
  refusal(render_with(R"("id": 7)", R"("id": 9007199254740992)"));   // 2^53
  refusal(render_with(R"("id": 7)", R"("id": 18446744073709551615)"));
  accepted(render_with(R"("id": 7)", R"("id": 9007199254740991)"));
  accepted(render_with(R"("id": 7)", R"("id": 0)"));
  EXPECT_NE(refusal(render_with(R"("id": 7, )", "")).find("missing field \"id\""), std::string::npos);
}

TEST(ParseRender, Camera) {
  // JSON has no infinity: a number beyond double's range is refused as malformed.
  EXPECT_EQ(refusal(render_with(R"("azimuth": 30)", R"("azimuth": 1e999)")), "malformed JSON");
  for (const char* bad : {"\"30\"", "null", "true", "[30]"})
    EXPECT_NE(refusal(render_with(R"("azimuth": 30)", std::string(R"("azimuth": )") + bad)).find("azimuth"),
              std::string::npos)
        << bad;
  refusal(render_with(R"("elevation": -10.5)", R"("elevation": "up")"));
  accepted(render_with(R"("azimuth": 30)", R"("azimuth": -720.25)"));
  for (const char* bad : {"0", "-1", "100.0001", "1e300"})
    EXPECT_NE(refusal(render_with(R"("zoom": 1.5)", std::string(R"("zoom": )") + bad)).find("zoom"), std::string::npos)
        << bad;
  accepted(render_with(R"("zoom": 1.5)", R"("zoom": 100)"));
  accepted(render_with(R"("zoom": 1.5)", R"("zoom": 0.001)"));
  EXPECT_NE(refusal(render_with(R"("perspective": true)", R"("perspective": 1)")).find("perspective"), std::string::npos);
  EXPECT_NE(refusal(render_with(R"("zoom": 1.5,)", "")).find("missing field \"zoom\""), std::string::npos);
  EXPECT_NE(refusal(render_with(R"("zoom": 1.5)", R"("zoom": 1.5, "roll": 3)")).find("unknown field \"roll\""),
            std::string::npos);
  refusal(render_with(R"({"azimuth": 30, "elevation": -10.5, "zoom": 1.5, "perspective": true})", "[30, 0, 1]"));
}

TEST(ParseRender, Size) {
  for (const char* bad : {"[15, 480]", "[640, 4097]", "[640]", "[640, 480, 1]", "[640.5, 480]", "640", "[\"640\", 480]",
                          "[-640, 480]", "{}"})
    EXPECT_NE(refusal(render_with("[640, 480]", bad)).find("render.size"), std::string::npos) << bad;
  accepted(render_with("[640, 480]", "[16, 4096]"));
}

TEST(ParseRender, Quality) {
  EXPECT_NE(refusal(render_with(R"("preview")", R"("best")")).find("render.quality"), std::string::npos);
  refusal(render_with(R"("preview")", "1"));
  refusal(render_with(R"(, "quality": "preview")", ""));
}

TEST(ParseRender, UnknownField) {
  EXPECT_NE(refusal(render_with(R"("id": 7)", R"("id": 7, "file": "/etc/passwd")")).find("unknown field \"file\""),
            std::string::npos);
}

TEST(ParseTransfer, Points) {
  const auto t = std::get<TransferRequest>(
      accepted(R"({"type": "transfer", "points": [[0, 0, 0, 0, 0], [100.5, 1, 0.5, 0.25, 1]]})"));
  ASSERT_EQ(t.points.size(), 2u);
  EXPECT_EQ(t.points[1], (TransferPoint{100.5, 1, 0.5, 0.25, 1}));
  EXPECT_TRUE(t.preset.empty());
  accepted(R"({"type": "transfer", "points": [[-1e6, 0, 0, 0, 0]]})");
}

TEST(ParseTransfer, PointRanges) {
  for (const char* bad : {"[[0, 1.5, 0, 0, 0]]", "[[0, 0, -0.1, 0, 0]]", "[[0, 0, 0, 2, 0]]", "[[0, 0, 0, 0, 1.01]]",
                          "[[0, 0, 0, 0]]", "[[0, 0, 0, 0, 0, 0]]", "[0]", "[]",
                          "[[\"0\", 0, 0, 0, 0]]", "[[0, null, 0, 0, 0]]", "{}", "3"})
    EXPECT_NE(refusal(std::string(R"({"type": "transfer", "points": )") + bad + "}").find("transfer.points"),
              std::string::npos)
        << bad;
}

TEST(ParseTransfer, PointsIncreaseAndAreAtMost256) {
  EXPECT_NE(refusal(R"({"type": "transfer", "points": [[1, 0, 0, 0, 0], [1, 0, 0, 0, 0]]})").find("greater"),
            std::string::npos);
  refusal(R"({"type": "transfer", "points": [[2, 0, 0, 0, 0], [1, 0, 0, 0, 0]]})");
  auto points = [](int n) {
    std::string text = R"({"type": "transfer", "points": [)";
    for (int i = 0; i < n; ++i) text += (i ? ", [" : "[") + std::to_string(i) + ", 0, 0, 0, 0.5]";
    return text + "]}";
  };
  accepted(points(256));
  EXPECT_NE(refusal(points(257)).find("1 to 256"), std::string::npos);
}

TEST(ParseTransfer, Preset) {
  EXPECT_EQ(std::get<TransferRequest>(accepted(R"({"type": "transfer", "preset": "ct-bone"})")).preset, "ct-bone");
  EXPECT_NE(refusal(R"({"type": "transfer", "preset": "../../etc/passwd"})").find("not one of: ct-skin, ct-bone"),
            std::string::npos);
  refusal(R"({"type": "transfer", "preset": 1})");
  EXPECT_NE(refusal(R"({"type": "transfer", "preset": "ct-bone", "points": [[0, 0, 0, 0, 0]]})").find("either"),
            std::string::npos);
  refusal(R"({"type": "transfer"})");
  refusal(R"({"type": "transfer", "preset": "ct-bone", "file": "x"})");
  EXPECT_TRUE(parse_client_message(R"({"type": "transfer", "preset": "ct-bone"})", MessageRules{}).error.find(
                  "(none)") != std::string::npos);
}

// A settings message names rows of the Renderer's table (api::settings_table), each in its row's
// JSON type; they arrive by name, as set_setting's text.
SettingsRequest settings_of(std::vector<std::pair<std::string, std::string>> values) { return SettingsRequest{values}; }

TEST(ParseSettings, RowsOfTheTableInTheirTypes) {
  const auto s = std::get<SettingsRequest>(accepted(R"({"type": "settings", "method": "bsbrc", "threads": 8})"));
  EXPECT_EQ(s, settings_of({{"method", "bsbrc"}, {"threads", "8"}}));
  const auto only = std::get<SettingsRequest>(accepted(R"({"type": "settings", "threads": 1})"));
  EXPECT_EQ(only, settings_of({{"threads", "1"}}));
  const auto many = std::get<SettingsRequest>(accepted(
      R"({"type": "settings", "step": 0.25, "skip_empty_ranks": false, "radix": [], "format": "rgba8", "background": [0, 0, 0, 1]})"));
  EXPECT_EQ(many, settings_of({{"background", "0,0,0,1"}, {"format", "rgba8"}, {"radix", ""},
                               {"skip_empty_ranks", "false"}, {"step", "0.25"}}));
  refusal(R"({"type": "settings", "step": 0})");
  refusal(R"({"type": "settings", "step": "fine"})");
  refusal(R"({"type": "settings", "format": "rgba9"})");
  refusal(R"({"type": "settings", "skip_empty_ranks": 1})");
  refusal(R"({"type": "settings", "split": "longest"})");  // chosen when the renderer is made
  refusal(R"({"type": "settings", "shading": true})");     // the page's points carry no shading
  refusal(R"({"type": "settings", "method": "icet"})");
  refusal(R"({"type": "settings", "threads": 0})");
  refusal(R"({"type": "settings", "threads": 9})");
  refusal(R"({"type": "settings", "threads": 2.5})");
  refusal(R"({"type": "settings"})");
  refusal(R"({"type": "settings", "threads": 2, "ranks": 4})");
}

TEST(ParseLatency, Fields) {
  const auto l = std::get<LatencyReport>(accepted(R"({"type": "latency", "id": 3, "ms": 41.5})"));
  EXPECT_EQ(l.id, 3);
  EXPECT_EQ(l.milliseconds, 41.5);
  refusal(R"({"type": "latency", "id": 3, "ms": -1})");
  refusal(R"({"type": "latency", "id": 3})");
  refusal(R"({"type": "latency", "id": 3, "ms": 1, "x": 0})");
}

TEST(ParseStep, IndexWithinTheSeries) {
  MessageRules series = test_rules();
  series.steps = 3;
  const auto step = [&](const std::string& text) { return parse_client_message(text, series); };
  const ParsedMessage last = step(R"({"type": "step", "index": 2})");
  ASSERT_TRUE(last.message) << last.error;
  EXPECT_EQ(std::get<StepRequest>(*last.message).index, 2);
  EXPECT_EQ(step(R"({"type": "step", "index": 3})").error, "step.index must be in 0..2, not 3");
  EXPECT_EQ(step(R"({"type": "step", "index": -1})").error, "step.index must be in 0..2, not -1");
  EXPECT_EQ(step(R"({"type": "step", "index": 1.5})").error, "step.index must be an integer, not a number");
  EXPECT_EQ(step(R"({"type": "step"})").error, "step: missing field \"index\"");
  EXPECT_EQ(step(R"({"type": "step", "index": 0, "file": "a.vti"})").error, "step: unknown field \"file\"");
  EXPECT_EQ(refusal(R"({"type": "step", "index": 0})"), "step: the volume is not a time series (sortlast view --steps A:B)");
}

TEST(ParseSettings, TheVolumeControlsAndTheirResets) {
  const auto s = std::get<SettingsRequest>(accepted(
      R"({"type": "settings", "range": [0, 100], "gradient_opacity": [0, 0, 50, 1], "clip_box": [0, 31.5, 0, 39, 0, 23]})"));
  EXPECT_EQ(s, settings_of({{"clip_box", "0,31.5,0,39,0,23"}, {"gradient_opacity", "0,0,50,1"}, {"range", "0,100"}}));
  const auto off = std::get<SettingsRequest>(
      accepted(R"({"type": "settings", "range": [], "gradient_opacity": [], "clip_box": []})"));
  EXPECT_EQ(off, settings_of({{"clip_box", ""}, {"gradient_opacity", ""}, {"range", ""}}));
  EXPECT_NE(refusal(R"({"type": "settings", "clip_box": [1, 0, 0, 1, 0, 1]})").find("clip_box"), std::string::npos);
  EXPECT_NE(refusal(R"({"type": "settings", "range": [5, 5]})").find("range"), std::string::npos);
  EXPECT_NE(refusal(R"({"type": "settings", "gradient_opacity": [10, 0, 5, 1]})").find("increasing"), std::string::npos);
}

TEST(ParseMessage, Malformed) {
  EXPECT_EQ(refusal("{"), "malformed JSON");
  EXPECT_EQ(refusal(""), "malformed JSON");
  EXPECT_EQ(refusal(kRender + "x"), "malformed JSON");
  EXPECT_EQ(refusal("{\"type\": \"render\xff\"}"), "malformed JSON");  // not UTF-8
  EXPECT_NE(refusal("[1, 2]").find("JSON object"), std::string::npos);
  EXPECT_NE(refusal("\"render\"").find("JSON object"), std::string::npos);
  EXPECT_NE(refusal(R"({"id": 1})").find("missing field \"type\""), std::string::npos);
  EXPECT_NE(refusal(R"({"type": "shutdown"})").find("message type"), std::string::npos);
  refusal(R"({"type": 1})");
  // Deep nesting within the size limit neither crashes nor is accepted.
  refusal(std::string(30000, '[') + std::string(30000, ']'));
}

TEST(ParseMessage, Oversize) {
  std::string big = R"({"type": "latency", "id": 3, "ms": 1})";
  big.append(kMaxClientMessageBytes - big.size(), ' ');
  accepted(big);  // exactly the limit, trailing white space allowed
  big += ' ';
  EXPECT_NE(refusal(big).find("over the 64 KiB limit"), std::string::npos);
}

TEST(MessageText, RoundTrips) {
  const ClientMessage messages[] = {
      RenderRequest{12, {0.1, 1.0 / 3.0, 2.5, true}, 1024, 768, Quality::full},
      TransferRequest{{{-3.25, 0.1, 0.2, 0.3, 0.4}, {1e5, 1, 1, 1, 1}}, {}},
      TransferRequest{{}, "ct-skin"},
      settings_of({{"method", "bs"}, {"threads", "3"}}),
      settings_of({{"threads", "2"}}),
      settings_of({{"background", "0,0.5,0,1"}, {"step", "0.3333333333333333"}, {"termination", "0.99"}}),
      LatencyReport{5, 12.75},
      StepRequest{4},
  };
  MessageRules rules = test_rules();
  rules.steps = 5;
  for (const auto& m : messages) {
    const std::string text = client_message_text(m);
    const ParsedMessage back = parse_client_message(text, rules);
    ASSERT_TRUE(back.message) << text << ": " << back.error;
    EXPECT_EQ(*back.message, m) << text;
  }
}

TEST(FrameRequestText, RoundTripsAndRefusesForeignText) {
  FrameRequest request;
  request.settings = settings_of({{"method", "bsbrc"}});
  request.transfer = TransferRequest{{}, "ct-bone"};
  request.render = RenderRequest{4, {10, 20, 2, false}, 256, 256, Quality::preview};
  EXPECT_EQ(frame_request_from_text(frame_request_text(request), test_rules()), request);
  MessageRules series = test_rules();
  series.steps = 2;
  request.step = StepRequest{1};
  EXPECT_EQ(frame_request_from_text(frame_request_text(request), series), request);
  EXPECT_THROW(frame_request_from_text(frame_request_text(request), test_rules()), std::invalid_argument);
  EXPECT_EQ(frame_request_from_text(frame_request_text(FrameRequest{}), test_rules()), FrameRequest{});
  EXPECT_THROW(frame_request_from_text("{", test_rules()), std::invalid_argument);
  EXPECT_THROW(frame_request_from_text(R"({"camera": {}})", test_rules()), std::invalid_argument);
  EXPECT_THROW(frame_request_from_text(R"({"render": {"type": "latency", "id": 1, "ms": 1}})", test_rules()),
               std::invalid_argument);
}

TEST(ServerMessages, FrameAndError) {
  const auto frame = frame_message(3, 320, 240, "jpeg", FrameStats{0.5, 0.25, 0.875}, 0.01, 1234);
  EXPECT_EQ(frame["type"], "frame");
  EXPECT_EQ(frame["id"], 3);
  EXPECT_EQ(frame["width"], 320);
  EXPECT_EQ(frame["height"], 240);
  EXPECT_EQ(frame["format"], "jpeg");
  EXPECT_EQ(frame["t_render"], 0.5);
  EXPECT_EQ(frame["t_composite"], 0.25);
  EXPECT_EQ(frame["t_frame"], 0.875);
  EXPECT_EQ(frame["bytes"], 1234);
  EXPECT_EQ(error_message("bad").dump(), R"({"message":"bad","type":"error"})");
  EXPECT_EQ(error_message("bad", 4)["id"], 4);
}

TEST(RequestMailbox, NewestRenderWinsSettingsMergeTransferStays) {
  RequestMailbox box;
  EXPECT_FALSE(box.take(std::chrono::milliseconds(1)));
  box.post(settings_of({{"method", "bs"}}));
  box.post(TransferRequest{{}, "ct-skin"});
  for (std::int64_t id = 0; id < 5; ++id) box.post(RenderRequest{id, {}, 64, 64, Quality::preview});
  box.post(settings_of({{"threads", "4"}}));
  box.post(LatencyReport{1, 2});
  const auto taken = box.take(std::chrono::milliseconds(1));
  ASSERT_TRUE(taken);
  EXPECT_EQ(taken->render->id, 4);
  EXPECT_EQ(taken->settings, settings_of({{"method", "bs"}, {"threads", "4"}}));
  EXPECT_EQ(taken->transfer->preset, "ct-skin");
  EXPECT_EQ(box.superseded(), 4);
  EXPECT_FALSE(box.take(std::chrono::milliseconds(1)));

  box.post(StepRequest{1});
  box.post(StepRequest{3});
  const auto steps = box.take(std::chrono::milliseconds(1));
  ASSERT_TRUE(steps);
  EXPECT_EQ(steps->step, StepRequest{3});
  EXPECT_FALSE(steps->render || steps->settings || steps->transfer);

  box.post(TransferRequest{{}, "ct-bone"});
  box.post(RenderRequest{9, {}, 64, 64, Quality::full});
  box.drop_render();
  const auto after_drop = box.take(std::chrono::milliseconds(1));
  ASSERT_TRUE(after_drop);
  EXPECT_FALSE(after_drop->render);
  EXPECT_TRUE(after_drop->transfer);
}

TEST(RequestMailbox, CloseWakesAWaitingTake) {
  RequestMailbox box;
  std::thread closer([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    box.close();
  });
  const auto start = std::chrono::steady_clock::now();
  EXPECT_FALSE(box.take(std::chrono::seconds(10)));
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(5));
  closer.join();
  box.post(RenderRequest{});
  EXPECT_FALSE(box.take(std::chrono::milliseconds(1)));
}

}  // namespace
}  // namespace sortlast::view
