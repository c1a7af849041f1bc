// The only file that includes Boost.Beast (it compiles slowly). One io_context on one thread
// runs every socket; the frame loop's calls reach it through net::post.
#include "sortlast/view/view_server.hpp"

#include "sortlast/api/settings_json.hpp"

#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <deque>
#include <mutex>
#include <optional>
#include <random>
#include <stdexcept>
#include <thread>
#include <variant>
#include <vector>

#include "sortlast/view/page_files.hpp"
#include "sortlast/view/request_mailbox.hpp"

namespace sortlast::view {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;
using Clock = std::chrono::steady_clock;

namespace {

constexpr std::uint16_t kReplacedCloseCode = 4001;
constexpr std::size_t kMaxQueuedMessages = 64;   // a page this far behind is disconnected
constexpr std::size_t kReadChunk = 16 * 1024;
constexpr std::size_t kMaxWireMessage = 16 * 1024 * 1024;  // Beast closes the socket beyond this
constexpr char kTokenPlaceholder[] = "__SORTLAST_TOKEN__";

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

bool equal_no_case(std::string_view a, std::string_view b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           return std::tolower(static_cast<unsigned char>(x)) == std::tolower(static_cast<unsigned char>(y));
         });
}

// Compares in time independent of where the strings differ.
bool equal_constant_time(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  unsigned char difference = 0;
  for (std::size_t i = 0; i < a.size(); ++i)
    difference = static_cast<unsigned char>(difference | (a[i] ^ b[i]));
  return difference == 0;
}

// The path of a request target and its query's `token` value.
struct Target {
  std::string_view path, token;
  bool has_token = false;
};

Target split_target(std::string_view target) {
  Target t;
  const auto question = target.find('?');
  t.path = target.substr(0, question);
  if (question == std::string_view::npos) return t;
  std::string_view query = target.substr(question + 1);
  while (!query.empty()) {
    const auto amp = query.find('&');
    const std::string_view pair = query.substr(0, amp);
    if (pair.substr(0, 6) == "token=") {
      t.token = pair.substr(6);
      t.has_token = true;
    }
    if (amp == std::string_view::npos) break;
    query.remove_prefix(amp + 1);
  }
  return t;
}

// A socket that stop() cuts.
class Connection {
 public:
  virtual ~Connection() = default;
  virtual void cut() = 0;
};

// One queued message (or a frame: header and image, sent back to back).
struct Outgoing {
  std::string header;                                  // a text message
  std::shared_ptr<const std::vector<std::uint8_t>> image;  // a frame's binary message, or null
  bool frame() const { return image != nullptr; }
};

}  // namespace

class ViewServer::Core {
 public:
  Core(const ServerOptions& options, ViewSetup setup);
  ~Core() { stop(); }

  void stop();
  class WebSocketSession;
  class HttpSession;

  // Set at construction, read-only afterwards.
  net::io_context ioc{1};
  tcp::acceptor acceptor{ioc};
  ServerOptions options;
  std::string token;
  std::uint16_t port = 0;
  std::string url_host;
  bool any_host = false;  // bound to every address: the Host header is not checked
  bool loopback = false;
  MessageRules rules;
  RequestMailbox mailbox;
  std::thread thread;
  std::atomic<bool> stopped{false};

  // Shared between the frame loop and the server's thread.
  mutable std::mutex mutex;
  ViewSetup setup;  // its settings and transfer follow what next_request handed out
  ViewStatistics stats;
  std::uint64_t generation = 0;        // of the active page; 0 before the first
  std::int64_t taken_render_id = -1;   // the last render handed out, and its page
  std::uint64_t taken_generation = 0;

  // The server's thread only.
  std::weak_ptr<WebSocketSession> active;
  std::vector<std::weak_ptr<Connection>> connections;  // every socket served, for stop()

  // Remembers `connection` for stop(), forgetting those that have ended.
  void track(const std::shared_ptr<Connection>& connection) {
    std::erase_if(connections, [](const std::weak_ptr<Connection>& c) { return c.expired(); });
    connections.push_back(connection);
  }

  void accept();
  bool host_allowed(std::string_view host) const;
  std::string hello_text();
  void attach(const std::shared_ptr<WebSocketSession>& session);
  void handle_text(WebSocketSession& session, std::string_view text);
  void refused(WebSocketSession& session, const std::string& message);
};

// One page's WebSocket: reads messages one at a time, writes a bounded queue.
class ViewServer::Core::WebSocketSession : public Connection, public std::enable_shared_from_this<WebSocketSession> {
 public:
  WebSocketSession(Core& core, beast::tcp_stream&& stream, http::request<http::empty_body>&& upgrade)
      : core_(core), ws_(std::move(stream)), upgrade_(std::move(upgrade)) {}

  std::uint64_t generation = 0;

  void start() {
    websocket::stream_base::timeout timeout{};
    timeout.handshake_timeout = std::chrono::seconds(10);
    timeout.idle_timeout = std::chrono::seconds(20);  // a page that answers no ping is gone
    timeout.keep_alive_pings = true;
    ws_.set_option(timeout);
    ws_.set_option(websocket::stream_base::decorator(
        [](websocket::response_type& res) { res.set(http::field::server, "sortlast view"); }));
    ws_.read_message_max(kMaxWireMessage);
    ws_.async_accept(upgrade_, [self = shared_from_this()](beast::error_code ec) {
      if (ec) return;
      self->core_.attach(self);
      self->read();
    });
  }

  // Queues a text message; a page too far behind is disconnected.
  void send_text(std::string text) { queue(Outgoing{std::move(text), nullptr}); }

  // Queues a frame, dropping the oldest frames that have not started beyond the limit.
  void send_frame(std::string header, std::shared_ptr<const std::vector<std::uint8_t>> image) {
    const std::size_t first_free = writing_ ? 1 : 0;
    std::size_t frames = 0;
    for (std::size_t i = first_free; i < queue_.size(); ++i) frames += queue_[i].frame();
    while (frames >= std::max<std::size_t>(core_.options.max_queued_frames, 1)) {
      const auto oldest = std::find_if(queue_.begin() + static_cast<std::ptrdiff_t>(first_free), queue_.end(),
                                       [](const Outgoing& o) { return o.frame(); });
      queue_.erase(oldest);
      --frames;
      std::lock_guard lock(core_.mutex);
      ++core_.stats.frames_dropped;
    }
    queue(Outgoing{std::move(header), std::move(image)});
  }

  // Closes with `code` and `reason`, after which nothing more is sent.
  void close(std::uint16_t code, const std::string& reason) {
    if (closing_) return;
    closing_ = true;
    close_reason_ = websocket::close_reason(static_cast<websocket::close_code>(code), reason);
    drop_unsent();
    if (!writing_) do_close();  // else on_written closes
  }

  void cut() override {
    beast::error_code ignored;
    beast::get_lowest_layer(ws_).socket().shutdown(tcp::socket::shutdown_both, ignored);
    beast::get_lowest_layer(ws_).socket().close(ignored);
  }

 private:
  void read() {
    ws_.async_read_some(buffer_, kReadChunk, [self = shared_from_this()](beast::error_code ec, std::size_t) {
      self->on_read(ec);
    });
  }

  void on_read(beast::error_code ec) {
    if (ec) return;  // closed, timed out or broken: the session ends with its last handler
    const std::size_t message_bytes = discarded_ + buffer_.size();
    if (message_bytes > kMaxClientMessageBytes) {  // keep counting, keep nothing
      discarded_ += buffer_.size();
      buffer_.consume(buffer_.size());
    }
    if (ws_.is_message_done()) {
      if (message_bytes > kMaxClientMessageBytes) {
        core_.refused(*this, "message of " + std::to_string(message_bytes) + " bytes is over the 64 KiB limit");
      } else if (!ws_.got_text()) {
        core_.refused(*this, "binary messages are not accepted; send JSON text");
      } else {
        const auto data = buffer_.cdata();
        core_.handle_text(*this, std::string_view(static_cast<const char*>(data.data()), data.size()));
      }
      buffer_.consume(buffer_.size());
      discarded_ = 0;
    }
    read();
  }

  void queue(Outgoing message) {
    if (closing_) return;
    if (queue_.size() >= kMaxQueuedMessages) {  // its writes are stuck: no close handshake can pass
      closing_ = true;
      drop_unsent();
      return cut();
    }
    queue_.push_back(std::move(message));
    if (!writing_) write_front();
  }

  void write_front() {
    writing_ = true;
    ws_.text(true);
    ws_.async_write(net::buffer(queue_.front().header),
                    [self = shared_from_this()](beast::error_code ec, std::size_t) { self->on_header_written(ec); });
  }

  void on_header_written(beast::error_code ec) {
    if (ec) return fail();
    if (!queue_.empty() && queue_.front().frame()) {
      ws_.binary(true);
      const auto& image = *queue_.front().image;
      ws_.async_write(net::buffer(image.data(), image.size()),
                      [self = shared_from_this()](beast::error_code e, std::size_t) { self->on_written(e); });
      return;
    }
    on_written(ec);
  }

  void on_written(beast::error_code ec) {
    if (ec) return fail();
    writing_ = false;
    if (closing_) return do_close();
    if (queue_.front().frame()) {
      std::lock_guard lock(core_.mutex);
      ++core_.stats.frames_sent;
      core_.stats.bytes_sent += static_cast<std::int64_t>(queue_.front().image->size());
    }
    queue_.pop_front();
    if (!queue_.empty()) write_front();
  }

  void fail() {
    writing_ = false;
    closing_ = true;
    queue_.clear();
  }

  // Forgets every queued message but the one being written, whose bytes the write still reads.
  void drop_unsent() { queue_.erase(queue_.begin() + (writing_ && !queue_.empty() ? 1 : 0), queue_.end()); }

  void do_close() {
    ws_.async_close(close_reason_, [self = shared_from_this()](beast::error_code) {});
  }

  Core& core_;
  websocket::stream<beast::tcp_stream> ws_;
  http::request<http::empty_body> upgrade_;
  beast::flat_buffer buffer_;
  std::size_t discarded_ = 0;  // bytes of the message being read dropped for being over the limit
  std::deque<Outgoing> queue_;  // the front is being written while writing_
  bool writing_ = false, closing_ = false;
  websocket::close_reason close_reason_;
};

// One HTTP connection: serves the page's files, or hands the socket to a WebSocketSession.
class ViewServer::Core::HttpSession : public Connection, public std::enable_shared_from_this<HttpSession> {
 public:
  HttpSession(Core& core, tcp::socket&& socket) : core_(core), stream_(std::move(socket)) {}

  void cut() override {
    if (upgraded_) return;  // the socket is the WebSocketSession's
    beast::error_code ignored;
    stream_.socket().shutdown(tcp::socket::shutdown_both, ignored);
    stream_.socket().close(ignored);
  }

  void read() {
    parser_.emplace();
    parser_->header_limit(8 * 1024);
    stream_.expires_after(std::chrono::seconds(30));
    http::async_read(stream_, buffer_, *parser_,
                     [self = shared_from_this()](beast::error_code ec, std::size_t) { self->on_read(ec); });
  }

 private:
  void on_read(beast::error_code ec) {
    if (ec == http::error::end_of_stream) {
      stream_.socket().shutdown(tcp::socket::shutdown_send, ec);
      return;
    }
    if (ec) {
      if (ec != beast::error::timeout && ec != net::error::operation_aborted)
        respond(http::status::bad_request, "text/plain", "bad request: " + ec.message() + "\n", false);
      return;
    }
    http::request<http::empty_body> req = parser_->release();
    const Target target = split_target(std::string_view(req.target().data(), req.target().size()));
    const auto host = req[http::field::host];
    if (!core_.host_allowed(std::string_view(host.data(), host.size())))
      return respond(http::status::forbidden, "text/plain", "forbidden: unexpected Host header\n", false);
    if (!target.has_token || !equal_constant_time(target.token, core_.token))
      return respond(http::status::forbidden, "text/plain", "forbidden: missing or wrong token\n", false);
    if (req.method() != http::verb::get)
      return respond(http::status::method_not_allowed, "text/plain", "only GET is served\n", req.keep_alive());
    if (target.path == "/ws") return upgrade(std::move(req), host);
    const std::string_view path = target.path == "/" ? "/index.html" : target.path;
    for (const PageFile& file : page_files()) {
      if (path.substr(1) != file.name) continue;
      std::string body(file.body);
      for (auto at = body.find(kTokenPlaceholder); at != std::string::npos; at = body.find(kTokenPlaceholder, at))
        body.replace(at, sizeof kTokenPlaceholder - 1, core_.token);
      return respond(http::status::ok, file.content_type, std::move(body), req.keep_alive());
    }
    respond(http::status::not_found, "text/plain", "not found\n", req.keep_alive());
  }

  void upgrade(http::request<http::empty_body>&& req, beast::string_view host) {
    if (!websocket::is_upgrade(req))
      return respond(http::status::upgrade_required, "text/plain", "/ws is a WebSocket\n", false);
    const auto origin = req[http::field::origin];
    if (!equal_no_case(std::string_view(origin.data(), origin.size()), "http://" + std::string(host)))
      return respond(http::status::forbidden, "text/plain", "forbidden: Origin does not match the page\n", false);
    stream_.expires_never();
    upgraded_ = true;
    const auto session = std::make_shared<WebSocketSession>(core_, std::move(stream_), std::move(req));
    core_.track(session);
    session->start();
  }

  void respond(http::status status, std::string_view content_type, std::string body, bool keep_alive) {
    auto res = std::make_shared<http::response<http::string_body>>(status, 11);
    res->set(http::field::server, "sortlast view");
    res->set(http::field::content_type, beast::string_view(content_type.data(), content_type.size()));
    res->set(http::field::cache_control, "no-store");
    res->set("X-Content-Type-Options", "nosniff");
    res->set("Referrer-Policy", "no-referrer");  // the token is in the page's address
    res->set("Content-Security-Policy", "default-src 'self'; img-src 'self' blob: data:; connect-src 'self'");
    res->keep_alive(keep_alive);
    res->body() = std::move(body);
    res->prepare_payload();
    http::async_write(stream_, *res, [self = shared_from_this(), res](beast::error_code ec, std::size_t) {
      if (ec || !res->keep_alive()) {
        self->stream_.socket().shutdown(tcp::socket::shutdown_send, ec);
        return;
      }
      self->read();
    });
  }

  Core& core_;
  beast::tcp_stream stream_;
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::empty_body>> parser_;
  bool upgraded_ = false;
};

ViewServer::Core::Core(const ServerOptions& opts, ViewSetup initial) : options(opts), setup(std::move(initial)) {
  token = options.token.empty() ? make_token() : options.token;
  rules.methods = setup.methods;
  for (const auto& p : setup.presets) rules.presets.push_back(p.name);
  rules.max_threads = std::max(setup.max_threads, 1);
  rules.steps = static_cast<std::int64_t>(setup.steps.size());

  beast::error_code ec;
  const auto address = net::ip::make_address(options.bind, ec);
  if (ec) throw std::runtime_error("cannot listen on \"" + options.bind + "\": not an IP address");
  const tcp::endpoint endpoint(address, options.port);
  const std::string where = options.bind + ":" + std::to_string(options.port);
  if (acceptor.open(endpoint.protocol(), ec); !ec) acceptor.set_option(net::socket_base::reuse_address(true), ec);
  if (!ec) acceptor.bind(endpoint, ec);
  if (!ec) acceptor.listen(net::socket_base::max_listen_connections, ec);
  if (ec) throw std::runtime_error("cannot listen on " + where + ": " + ec.message());
  port = acceptor.local_endpoint().port();
  any_host = address.is_unspecified();
  loopback = address.is_loopback();
  url_host = any_host ? net::ip::host_name() : address.is_v6() ? "[" + options.bind + "]" : options.bind;

  accept();
  thread = std::thread([this] {
    for (;;) {
      try {
        ioc.run();
        return;
      } catch (const std::exception& e) {  // a handler's bug: report it and keep serving
        std::fprintf(stderr, "sortlast view: server error: %s\n", e.what());
      }
    }
  });
}

void ViewServer::Core::stop() {
  if (stopped.exchange(true)) return;
  mailbox.close();
  net::post(ioc, [this] {
    beast::error_code ignored;
    acceptor.close(ignored);
    for (const auto& connection : connections)
      if (const auto c = connection.lock()) c->cut();
    ioc.stop();
  });
  if (thread.joinable()) thread.join();
}

void ViewServer::Core::accept() {
  acceptor.async_accept([this](beast::error_code ec, tcp::socket socket) {
    if (ec == net::error::operation_aborted || !acceptor.is_open()) return;
    if (!ec) {
      const auto session = std::make_shared<HttpSession>(*this, std::move(socket));
      track(session);
      session->read();
    }
    accept();
  });
}

bool ViewServer::Core::host_allowed(std::string_view host) const {
  if (any_host) return true;
  const std::string suffix = ":" + std::to_string(port);
  if (equal_no_case(host, url_host + suffix)) return true;
  return loopback && (equal_no_case(host, "localhost" + suffix) ||
                                   equal_no_case(host, "127.0.0.1" + suffix) || equal_no_case(host, "[::1]" + suffix));
}

std::string ViewServer::Core::hello_text() {
  std::lock_guard lock(mutex);
  nlohmann::json presets = nlohmann::json::array();
  for (const auto& p : setup.presets)
    presets.push_back({{"name", p.name}, {"points", transfer_points_json(p.points)}, {"normalized", p.normalized}});
  nlohmann::json transfer = setup.transfer.preset.empty()
                                ? nlohmann::json{{"points", transfer_points_json(setup.transfer.points)}}
                                : nlohmann::json{{"preset", setup.transfer.preset}};
  // Every setting the page may change, with its row (for a control of the right kind) and value.
  nlohmann::json settings = nlohmann::json::array();
  for (const api::SettingInfo& info : api::settings_table()) {
    if (!info.per_frame || info.name == "shading") continue;
    const char* types[] = {"word", "integer", "number", "flag", "integers", "numbers"};
    settings.push_back({{"name", info.name},
                        {"type", types[static_cast<int>(info.type)]},
                        {"help", info.help},
                        {"choices", api::setting_choices(info.name)},
                        {"value", api::setting_json(setup.settings, info)}});
  }
  return nlohmann::json{
      {"type", "hello"},
      {"settings", settings},
      {"volume", setup.volume},
      {"value_range", {setup.value_min, setup.value_max}},
      {"histogram", setup.histogram},
      {"bounds", setup.bounds},
      {"gradient_max", setup.gradient_max},
      {"steps", setup.steps},
      {"step", setup.step},
      {"presets", presets},
      {"transfer", transfer},
      {"methods", setup.methods},
      {"method", setup.method},
      {"threads", setup.threads},
      {"max_threads", setup.max_threads},
      {"ranks", setup.ranks},
      {"camera", {{"azimuth", setup.camera.azimuth}, {"elevation", setup.camera.elevation},
                  {"zoom", setup.camera.zoom}, {"perspective", setup.camera.perspective}}},
      {"size", {setup.width, setup.height}},
      {"limits", {{"max_message_bytes", kMaxClientMessageBytes}, {"min_side", kMinImageSide},
                  {"max_side", kMaxImageSide}, {"max_points", kMaxTransferPoints}, {"max_zoom", kMaxZoom}}},
  }.dump();
}

void ViewServer::Core::attach(const std::shared_ptr<WebSocketSession>& session) {
  if (auto old = active.lock()) old->close(kReplacedCloseCode, "replaced by a newer page");
  active = session;
  mailbox.drop_render();
  {
    std::lock_guard lock(mutex);
    session->generation = ++generation;
    ++stats.pages_connected;
  }
  session->send_text(hello_text());
}

void ViewServer::Core::refused(WebSocketSession& session, const std::string& message) {
  {
    std::lock_guard lock(mutex);
    ++stats.messages_refused;
  }
  session.send_text(error_message(message).dump());
}

void ViewServer::Core::handle_text(WebSocketSession& session, std::string_view text) {
  ParsedMessage parsed = parse_client_message(text, rules);
  if (!parsed.message) return refused(session, parsed.error);
  if (active.lock().get() != &session) return;  // a replaced page's last words
  if (const auto* latency = std::get_if<LatencyReport>(&*parsed.message)) {
    std::lock_guard lock(mutex);
    ViewStatistics& s = stats;
    s.last_latency_ms = latency->milliseconds;
    s.mean_latency_ms += (latency->milliseconds - s.mean_latency_ms) / static_cast<double>(++s.latency_reports);
    return;
  }
  mailbox.post(*parsed.message);
}

std::string make_token() {
  static constexpr char alphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789-_";
  std::random_device random;
  std::string token;
  // 22 characters of 6 bits each: 132 bits, every character from fresh entropy.
  for (int i = 0; i < 22; ++i) token += alphabet[random() & 63u];
  return token;
}

bool is_loopback_address(const std::string& address) {
  beast::error_code ec;
  const auto parsed = net::ip::make_address(address, ec);
  return !ec && parsed.is_loopback();
}

ViewServer::ViewServer(const ServerOptions& options, ViewSetup setup)
    : core_(std::make_unique<Core>(options, std::move(setup))) {}

ViewServer::~ViewServer() = default;

std::uint16_t ViewServer::port() const { return core_->port; }
const std::string& ViewServer::token() const { return core_->token; }
const MessageRules& ViewServer::rules() const { return core_->rules; }

std::string ViewServer::url() const {
  return "http://" + core_->url_host + ":" + std::to_string(core_->port) + "/?token=" + core_->token;
}

std::optional<FrameRequest> ViewServer::next_request(std::chrono::milliseconds timeout) {
  std::optional<FrameRequest> request = core_->mailbox.take(timeout);
  if (!request) return request;
  std::lock_guard lock(core_->mutex);
  if (request->settings) {
    for (const auto& [name, text] : request->settings->values) {
      api::set_setting(core_->setup.settings, name, text);
      if (name == "method") core_->setup.method = text;
      if (name == "threads") core_->setup.threads = core_->setup.settings.threads;
    }
  }
  if (request->transfer) core_->setup.transfer = *request->transfer;
  if (request->step) core_->setup.step = request->step->index;
  if (request->render) {
    core_->taken_render_id = request->render->id;
    core_->taken_generation = core_->generation;
    core_->setup.camera = request->render->camera;
  }
  return request;
}

void ViewServer::send_frame(const RenderRequest& request, const PixelView& image, const FrameStats& stats) {
  const auto start = Clock::now();
  auto bytes = std::make_shared<const std::vector<std::uint8_t>>(encode_frame(image, request.quality));
  std::string header =
      frame_message(request.id, image.width, image.height, frame_format(request.quality), stats, seconds_since(start),
                    bytes->size())
          .dump();
  std::uint64_t generation = 0;
  {
    std::lock_guard lock(core_->mutex);
    generation = request.id == core_->taken_render_id ? core_->taken_generation : core_->generation;
  }
  Core& core = *core_;
  net::post(core.ioc, [&core, generation, header = std::move(header), bytes = std::move(bytes)]() mutable {
    const auto session = core.active.lock();
    if (session && session->generation == generation) return session->send_frame(std::move(header), std::move(bytes));
    std::lock_guard lock(core.mutex);
    ++core.stats.frames_dropped;
  });
}

void ViewServer::send_error(const std::string& message, std::optional<std::int64_t> id) {
  Core& core = *core_;
  net::post(core.ioc, [&core, text = error_message(message, id).dump()]() mutable {
    if (const auto session = core.active.lock()) session->send_text(std::move(text));
  });
}

void ViewServer::stop() { core_->stop(); }
bool ViewServer::stopped() const { return core_->stopped; }

ViewStatistics ViewServer::statistics() const {
  std::lock_guard lock(core_->mutex);
  ViewStatistics s = core_->stats;
  s.frames_superseded = core_->mailbox.superseded();
  return s;
}

}  // namespace sortlast::view
