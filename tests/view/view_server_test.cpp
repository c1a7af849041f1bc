// The server path end to end over loopback, without MPI: a ViewServer with the synthetic frame
// loop in place of the ranks, and Beast clients playing the page (and worse clients).
#include <gtest/gtest.h>

#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>

#include <cctype>
#include <chrono>
#include <memory>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

#include "synthetic_frames.hpp"

namespace sortlast::view {
namespace {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;
using nlohmann::json;
using namespace std::chrono_literals;

// A server with the stand-in loop on a thread of its own.
class ServedView {
 public:
  explicit ServedView(std::chrono::milliseconds render_time = 5ms, std::size_t max_queued_frames = 2)
      : setup_(synthetic_setup()), server_(ServerOptions{"127.0.0.1", 0, "", max_queued_frames}, setup_),
        loop_([this, render_time] { serve_synthetic_frames(server_, setup_, render_time, record_); }) {}
  ~ServedView() {
    server_.stop();
    loop_.join();
  }
  ViewServer& server() { return server_; }
  LoopRecord& record() { return record_; }
  std::string host() const { return "127.0.0.1:" + std::to_string(server_.port()); }

 private:
  ViewSetup setup_;
  ViewServer server_;
  LoopRecord record_;
  std::thread loop_;
};

struct HttpAnswer {
  unsigned status = 0;
  std::string body;
};

HttpAnswer http_get(std::uint16_t port, const std::string& target, const std::string& host) {
  net::io_context ioc;
  tcp::socket socket(ioc);
  socket.connect(tcp::endpoint(net::ip::address_v4::loopback(), port));
  http::request<http::empty_body> req(http::verb::get, target, 11);
  req.set(http::field::host, host);
  http::write(socket, req);
  beast::flat_buffer buffer;
  http::response<http::string_body> res;
  http::read(socket, buffer, res);
  return {res.result_int(), res.body()};
}

// The HTTP status of a WebSocket upgrade of `target` from `origin` (none when empty).
unsigned upgrade_status(std::uint16_t port, const std::string& target, const std::string& origin) {
  net::io_context ioc;
  tcp::socket socket(ioc);
  socket.connect(tcp::endpoint(net::ip::address_v4::loopback(), port));
  http::request<http::empty_body> req(http::verb::get, target, 11);
  req.set(http::field::host, "127.0.0.1:" + std::to_string(port));
  req.set(http::field::upgrade, "websocket");
  req.set(http::field::connection, "Upgrade");
  req.set(http::field::sec_websocket_key, "dGhlIHNhbXBsZSBub25jZQ==");
  req.set(http::field::sec_websocket_version, "13");
  if (!origin.empty()) req.set(http::field::origin, origin);
  http::write(socket, req);
  beast::flat_buffer buffer;
  http::response_parser<http::empty_body> res;
  res.skip(true);  // a 101 has no body to wait for
  http::read_header(socket, buffer, res);
  return res.get().result_int();
}

// A page's WebSocket, synchronous.
class Page {
 public:
  // Connects; `status` is the upgrade's HTTP status (101 when accepted).
  Page(std::uint16_t port, const std::string& target, const std::string& origin) : ws_(ioc_) {
    ws_.next_layer().connect(tcp::endpoint(net::ip::address_v4::loopback(), port));
    ws_.set_option(websocket::stream_base::decorator(
        [origin](websocket::request_type& req) { req.set(http::field::origin, origin); }));
    websocket::response_type res;
    beast::error_code ec;
    ws_.handshake(res, "127.0.0.1:" + std::to_string(port), target, ec);
    status = res.result_int();
  }
  unsigned status = 0;

  void send(const std::string& text) {
    ws_.text(true);
    ws_.write(net::buffer(text));
  }
  void send_binary(const std::string& bytes) {
    ws_.binary(true);
    ws_.write(net::buffer(bytes));
  }
  // The next message: JSON text, or the bytes of a binary one in `binary`.
  json next(std::string* binary = nullptr) {
    beast::flat_buffer buffer;
    ws_.read(buffer);
    std::string data = beast::buffers_to_string(buffer.data());
    if (!ws_.got_text()) {
      EXPECT_NE(binary, nullptr) << "unexpected binary message";
      if (binary) *binary = std::move(data);
      return json{{"type", "binary"}};
    }
    return json::parse(data);
  }
  // Reads until the connection closes; the close code (0 when it broke without one).
  int read_until_closed() {
    for (;;) {
      beast::flat_buffer buffer;
      beast::error_code ec;
      ws_.read(buffer, ec);
      if (ec) return ws_.reason().code;
    }
  }
  json hello() {
    json h = next();
    EXPECT_EQ(h["type"], "hello");
    return h;
  }
  tcp::socket& socket() { return ws_.next_layer(); }

 private:
  net::io_context ioc_;
  websocket::stream<tcp::socket> ws_;
};

std::string render_text(std::int64_t id, const std::string& quality, int size = 64, double azimuth = 0) {
  return json{{"type", "render"},
              {"id", id},
              {"camera", {{"azimuth", azimuth}, {"elevation", 10}, {"zoom", 1}, {"perspective", false}}},
              {"size", {size, size}},
              {"quality", quality}}
      .dump();
}

std::string ws_target(const ViewServer& server) { return "/ws?token=" + server.token(); }
std::string origin(const ServedView& view) { return "http://" + view.host(); }

TEST(Token, IsLongRandomAndUrlSafe) {
  const std::string a = make_token(), b = make_token();
  EXPECT_GE(a.size(), 22u);  // 22 characters of 6 bits: 132 bits
  EXPECT_NE(a, b);
  for (char c : a) EXPECT_TRUE(std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_') << c;
}

TEST(ViewServer, ServesThePageOnlyWithTheToken) {
  ServedView view;
  ViewServer& server = view.server();
  EXPECT_EQ(server.url(), "http://" + view.host() + "/?token=" + server.token());
  const HttpAnswer page = http_get(server.port(), "/?token=" + server.token(), view.host());
  EXPECT_EQ(page.status, 200u);
  EXPECT_NE(page.body.find("<html"), std::string::npos);
  EXPECT_NE(page.body.find(server.token()), std::string::npos);  // the page's own links carry it
  EXPECT_EQ(http_get(server.port(), "/viewer.js?token=" + server.token(), view.host()).status, 200u);
  EXPECT_EQ(http_get(server.port(), "/viewer.css?token=" + server.token(), view.host()).status, 200u);
  EXPECT_EQ(http_get(server.port(), "/nothing?token=" + server.token(), view.host()).status, 404u);
  EXPECT_EQ(http_get(server.port(), "/../../etc/passwd?token=" + server.token(), view.host()).status, 404u);
  for (const std::string& target : {std::string("/"), std::string("/?token="), std::string("/?token=x"),
                                    "/?token=" + server.token() + "x", std::string("/viewer.js")}) {
    const HttpAnswer refused = http_get(server.port(), target, view.host());
    EXPECT_EQ(refused.status, 403u) << target;
    EXPECT_EQ(refused.body.find("<html"), std::string::npos) << target;
  }
  // Another Host (a DNS-rebinding page) is refused even with the token.
  EXPECT_EQ(http_get(server.port(), "/?token=" + server.token(), "evil.example:" + std::to_string(server.port())).status,
            403u);
  EXPECT_EQ(http_get(server.port(), "/?token=" + server.token(), "localhost:" + std::to_string(server.port())).status,
            200u);
}

TEST(ViewServer, RefusesTheWebSocketWithoutTokenOrWithAnotherOrigin) {
  ServedView view;
  ViewServer& server = view.server();
  EXPECT_EQ(upgrade_status(server.port(), "/ws", origin(view)), 403u);
  EXPECT_EQ(upgrade_status(server.port(), "/ws?token=nope", origin(view)), 403u);
  EXPECT_EQ(upgrade_status(server.port(), ws_target(server), "http://evil.example"), 403u);
  EXPECT_EQ(upgrade_status(server.port(), ws_target(server), "http://127.0.0.1:1"), 403u);
  EXPECT_EQ(upgrade_status(server.port(), ws_target(server), ""), 403u);
  EXPECT_EQ(upgrade_status(server.port(), ws_target(server), origin(view)), 101u);
  EXPECT_EQ(upgrade_status(server.port(), ws_target(server), "http://LOCALHOST:" + std::to_string(server.port())), 403u)
      << "Origin must name the Host the request was sent to";
  Page page(server.port(), ws_target(server), origin(view));
  EXPECT_EQ(page.status, 101u);
  const json hello = page.hello();
  EXPECT_EQ(hello["volume"], "synthetic");
  EXPECT_EQ(hello["histogram"].size(), 128u);
  EXPECT_EQ(hello["presets"].size(), 3u);
  EXPECT_EQ(hello["methods"].size(), 4u);
  EXPECT_EQ(hello["transfer"]["preset"], "ct-skin");
  EXPECT_EQ(hello["bounds"], json::parse("[0, 63, 0, 39, 0, 23]"));
  EXPECT_EQ(hello["gradient_max"], 255.0);
  EXPECT_EQ(hello["steps"], json::parse("[10, 20, 30, 40, 50]"));
  EXPECT_EQ(hello["step"], 0);
  EXPECT_EQ(hello["presets"][0]["normalized"], false);
}

TEST(ViewServer, AnswersRendersWithJpegPreviewsAndPngFrames) {
  ServedView view;
  Page page(view.server().port(), ws_target(view.server()), origin(view));
  page.hello();
  page.send(render_text(1, "preview", 200));
  json header = page.next();
  EXPECT_EQ(header["type"], "frame");
  EXPECT_EQ(header["id"], 1);
  EXPECT_EQ(header["format"], "jpeg");
  EXPECT_EQ(header["width"], 100);  // half resolution
  EXPECT_EQ(header["height"], 100);
  EXPECT_GT(header["t_render"].get<double>(), 0);
  std::string image;
  page.next(&image);
  EXPECT_EQ(header["bytes"], image.size());
  ASSERT_GE(image.size(), 4u);
  EXPECT_EQ(image.substr(0, 3), "\xff\xd8\xff");

  page.send(render_text(2, "full", 200));
  header = page.next();
  EXPECT_EQ(header["format"], "png");
  EXPECT_EQ(header["width"], 200);
  page.next(&image);
  EXPECT_EQ(image.substr(0, 8), "\x89PNG\r\n\x1a\n");
}

TEST(ViewServer, AnswersBadMessagesWithErrorsAndKeepsTheConnection) {
  ServedView view;
  Page page(view.server().port(), ws_target(view.server()), origin(view));
  page.hello();
  const std::pair<std::string, std::string> cases[] = {
      {"{not json", "malformed JSON"},
      {R"({"type": "render", "id": 1})", "missing field"},
      {R"({"type": "render", "id": 1, "camera": {"azimuth": 0, "elevation": 0, "zoom": 0}, "size": [64, 64], "quality": "full"})",
       "zoom"},
      {R"({"type": "transfer", "preset": "ct-skin", "path": "/etc/passwd"})", "unknown field"},
      {R"({"type": "transfer", "points": [[1, 0, 0, 0, 0], [0, 0, 0, 0, 0]]})", "greater"},
      {std::string(70 * 1024, ' '), "over the 64 KiB limit"},
      {std::string(2 * 1024 * 1024, 'x'), "over the 64 KiB limit"},
  };
  for (const auto& [text, expected] : cases) {
    page.send(text);
    const json answer = page.next();
    EXPECT_EQ(answer["type"], "error") << text.substr(0, 80);
    EXPECT_NE(answer["message"].get<std::string>().find(expected), std::string::npos)
        << text.substr(0, 80) << " -> " << answer["message"];
  }
  page.send_binary("\x01\x02");
  EXPECT_NE(page.next()["message"].get<std::string>().find("binary"), std::string::npos);
  EXPECT_EQ(view.record().frames, 0);  // nothing reached the loop
  page.send(render_text(5, "preview"));
  EXPECT_EQ(page.next()["id"], 5);  // still open
  EXPECT_GE(view.server().statistics().messages_refused, 8);
}

TEST(ViewServer, TheNewestRenderWins) {
  ServedView view(100ms);  // slow ranks
  Page page(view.server().port(), ws_target(view.server()), origin(view));
  page.hello();
  for (int id = 0; id < 20; ++id) page.send(render_text(id, "preview", 64, id));
  int frames = 0;
  for (;;) {
    const json header = page.next();
    ASSERT_EQ(header["type"], "frame");
    std::string image;
    page.next(&image);
    ++frames;
    if (header["id"] == 19) break;
  }
  EXPECT_LT(frames, 10);
  EXPECT_GT(view.server().statistics().frames_superseded, 0);
}

TEST(ViewServer, TransferAndSettingsReachTheLoopAndTheNextPagesHello) {
  ServedView view;
  Page page(view.server().port(), ws_target(view.server()), origin(view));
  page.hello();
  page.send(R"({"type": "transfer", "points": [[0, 0, 0, 0, 0], [255, 1, 0, 0, 1]]})");
  page.send(R"({"type": "settings", "method": "bs", "threads": 2})");
  page.send(render_text(1, "full"));
  EXPECT_EQ(page.next()["id"], 1);
  std::string image;
  page.next(&image);
  EXPECT_EQ(view.record().transfers, 1);
  EXPECT_EQ(view.record().settings, 1);
  Page next(view.server().port(), ws_target(view.server()), origin(view));
  const json hello = next.hello();
  EXPECT_EQ(hello["method"], "bs");
  EXPECT_EQ(hello["threads"], 2);
  EXPECT_EQ(hello["transfer"]["points"][1][1], 1.0);
}

TEST(ViewServer, AStepReachesTheLoopAndTheNextPagesHello) {
  ServedView view;
  Page page(view.server().port(), ws_target(view.server()), origin(view));
  page.hello();
  page.send(R"({"type": "step", "index": 5})");
  EXPECT_EQ(page.next()["message"], "step.index must be in 0..4, not 5");
  page.send(R"({"type": "step", "index": 3})");
  page.send(render_text(1, "full"));
  EXPECT_EQ(page.next()["id"], 1);
  std::string image;
  page.next(&image);
  EXPECT_EQ(view.record().steps, 1);
  Page next(view.server().port(), ws_target(view.server()), origin(view));
  EXPECT_EQ(next.hello()["step"], 3);
}

TEST(ViewServer, ANewPageReplacesTheOld) {
  ServedView view;
  Page first(view.server().port(), ws_target(view.server()), origin(view));
  first.hello();
  Page second(view.server().port(), ws_target(view.server()), origin(view));
  second.hello();
  EXPECT_EQ(first.read_until_closed(), 4001);
  second.send(render_text(3, "preview"));
  EXPECT_EQ(second.next()["id"], 3);
  EXPECT_EQ(view.server().statistics().pages_connected, 2);
}

TEST(ViewServer, APageThatNeverReadsDoesNotStallTheLoop) {
  ServedView view(1ms, 2);
  Page stuck(view.server().port(), ws_target(view.server()), origin(view));
  stuck.socket().set_option(net::socket_base::receive_buffer_size(4096));
  // Full frames of 1024^2 pixels, asked for one after another and never read.
  for (int id = 0; id < 40; ++id) {
    const auto before = view.record().frames.load();
    stuck.send(render_text(id, "full", 1024, id));
    const auto deadline = std::chrono::steady_clock::now() + 10s;
    while (view.record().frames == before && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(1ms);
  }
  EXPECT_GE(view.record().frames, 30);
  EXPECT_LT(view.record().longest_send_seconds.load(), 2.0);  // encoding only, never the socket
  const ViewStatistics stats = view.server().statistics();
  EXPECT_GT(stats.frames_dropped, 0) << stats.frames_sent << " frames sent";
  // A good page still connects and is served at once.
  Page good(view.server().port(), ws_target(view.server()), origin(view));
  good.hello();
  good.send(render_text(1000, "preview"));
  EXPECT_EQ(good.next()["id"], 1000);
}

TEST(ViewServer, StopEndsEverythingQuickly) {
  auto view = std::make_unique<ServedView>();
  Page page(view->server().port(), ws_target(view->server()), origin(*view));
  page.hello();
  const auto start = std::chrono::steady_clock::now();
  view->server().stop();
  EXPECT_LT(std::chrono::steady_clock::now() - start, 500ms);
  page.read_until_closed();  // the page's socket is cut, not left open until the server is destroyed
  EXPECT_LT(std::chrono::steady_clock::now() - start, 500ms);
  EXPECT_TRUE(view->server().stopped());
  EXPECT_FALSE(view->server().next_request(10s));
  EXPECT_LT(std::chrono::steady_clock::now() - start, 1s);
  view.reset();
  EXPECT_LT(std::chrono::steady_clock::now() - start, 1s);
}

TEST(ViewServer, ListenErrorsNameTheAddress) {
  EXPECT_THROW(ViewServer(ServerOptions{"not-an-address", 0, "", 2}, synthetic_setup()), std::runtime_error);
  ViewServer first(ServerOptions{}, synthetic_setup());
  try {
    ViewServer second(ServerOptions{"127.0.0.1", first.port(), "", 2}, synthetic_setup());
    ADD_FAILURE() << "a second server listened on the same port";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot listen on 127.0.0.1:" + std::to_string(first.port())),
              std::string::npos)
        << e.what();
  }
  EXPECT_TRUE(is_loopback_address("127.0.0.1"));
  EXPECT_TRUE(is_loopback_address("::1"));
  EXPECT_FALSE(is_loopback_address("0.0.0.0"));
  EXPECT_FALSE(is_loopback_address("localhost"));
}

}  // namespace
}  // namespace sortlast::view
