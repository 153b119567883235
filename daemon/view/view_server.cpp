#include "daemon/view/view_server.hpp"

#include <arpa/inet.h>
#include <civetweb.h>
#include <netinet/in.h>
#include <spdlog/spdlog.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <condition_variable>
#include <cstring>
#include <filesystem>

#include "daemon/view/socket_send_buffer.hpp"
#include "daemon/view/view_messages.hpp"
#include "daemon/view/view_request.hpp"
#include "drivers/bounded_queue.hpp"

namespace demtrack::daemon {

namespace {

// A client sends us nothing but pings and pongs (civetweb answers those)
// and the close; a text or binary message longer than this is hostile.
constexpr std::size_t kMaxClientMessageBytes = 1024;
// How long one send to a client may block before it counts as failed
// (civetweb's request_timeout_ms, also the longest an HTTP request may take
// to arrive). Long: a busy browser that reads late only loses frames from
// its queue meanwhile; a failed send may have cut a frame in two, so that
// client is closed (at its next pong, see ws_data).
constexpr const char* kSendTimeoutMs = "10000";
// Each client's kernel send buffer (socket_send_buffer.hpp): a few frames
// (a frame message is about 7 KB), so a client that stops reading loses
// frames in its own queue within a fraction of a second.
constexpr int kClientSendBufferBytes = 32 * 1024;

ViewServer* server_of(const mg_connection* conn) {
  return static_cast<ViewServer*>(mg_get_request_info(conn)->user_data);
}

int on_request(mg_connection* conn, void* /*cbdata*/) {
  return server_of(conn)->handle_request(conn);
}
int on_ws_connect(const mg_connection* conn, void* /*cbdata*/) {
  return server_of(conn)->ws_connect(conn);
}
void on_ws_ready(mg_connection* conn, void* /*cbdata*/) { server_of(conn)->ws_ready(conn); }
int on_ws_data(mg_connection* conn, int bits, char* data, std::size_t len, void* /*cbdata*/) {
  return server_of(conn)->ws_data(conn, bits, data, len);
}
void on_ws_close(const mg_connection* conn, void* /*cbdata*/) { server_of(conn)->ws_close(conn); }
// civetweb's own messages (also from mg_start2's stand-in connection, whose
// request_info is not filled: the context's user data is).
int on_log(const mg_connection* conn, const char* message) {
  const mg_context* ctx = conn != nullptr ? mg_get_context(conn) : nullptr;
  void* user = ctx != nullptr ? mg_get_user_data(ctx) : nullptr;
  if (user != nullptr)
    static_cast<ViewServer*>(user)->note_error(std::string("civetweb: ") + message);
  return 1;  // handled: civetweb prints nothing itself
}

// Connects to our own listening socket and hangs up (see stop()).
void poke_listener(const std::string& address, std::uint16_t port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return;
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(port);
  // Bound to every interface: loopback reaches it too.
  if (address == "0.0.0.0" || ::inet_pton(AF_INET, address.c_str(), &a.sin_addr) != 1)
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  (void)::connect(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a);
  ::close(fd);
}

std::string peer_of(const mg_connection* conn) {
  const mg_request_info* ri = mg_get_request_info(conn);
  return std::string(ri->remote_addr) + ":" + std::to_string(ri->remote_port);
}

void send_json(mg_connection* conn, int code, const std::string& body) {
  mg_response_header_start(conn, code);
  mg_response_header_add(conn, "Content-Type", "application/json", -1);
  mg_response_header_add(conn, "Cache-Control", "no-store", -1);
  mg_response_header_add(conn, "Content-Length", std::to_string(body.size()).c_str(), -1);
  mg_response_header_send(conn);
  mg_write(conn, body.data(), body.size());
}

std::string json_string(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      out += ' ';
    } else {
      out += c;
    }
  }
  return out + "\"";
}

}  // namespace

struct ViewServer::Client {
  Client(mg_connection* c, std::string n, std::size_t capacity)
      : conn(c), name(std::move(n)), queue(capacity) {}
  mg_connection* conn;
  std::string name;
  drivers::BoundedQueue<std::shared_ptr<const std::string>> queue;
  std::atomic<std::uint64_t> sent{0};
  std::atomic<std::uint64_t> errors{0};
  std::atomic<bool> failed{false};
  std::thread writer;

  void run() {
    while (!failed.load()) {
      auto m = queue.pop_for(std::chrono::milliseconds(200));
      if (!m) {
        if (closed.load()) break;
        continue;
      }
      if (mg_websocket_write(conn, MG_WEBSOCKET_OPCODE_TEXT, (*m)->data(), (*m)->size()) <= 0) {
        errors.fetch_add(1);
        failed.store(true);  // the connection is gone or stuck: civetweb closes it
        break;
      }
      sent.fetch_add(1);
    }
  }
  std::atomic<bool> closed{false};
};

std::unique_ptr<ViewServer> ViewServer::start(const ViewOptions& options, std::string scene_json,
                                              Controls controls, std::string& error) {
  if (options.page_dir.empty() ||
      !std::filesystem::is_regular_file(std::filesystem::path(options.page_dir) / "index.html")) {
    error = "view: no index.html in the page folder '" + options.page_dir + "'";
    return nullptr;
  }
  static const bool initialised = [] {
    mg_init_library(MG_FEATURES_WEBSOCKET);
    return true;
  }();
  (void)initialised;
  std::unique_ptr<ViewServer> s(
      new ViewServer(options, std::move(scene_json), std::move(controls)));
  const std::string listen = options.address + ":" + std::to_string(options.port);
  const std::string threads = std::to_string(options.max_clients + 4);
  const char* mg_options[] = {"listening_ports",
                              listen.c_str(),
                              "num_threads",
                              threads.c_str(),
                              "request_timeout_ms",
                              kSendTimeoutMs,
                              "enable_websocket_ping_pong",
                              "yes",
                              "websocket_timeout_ms",
                              "5000",
                              "enable_directory_listing",
                              "no",
                              "enable_keep_alive",
                              "yes",
                              nullptr};
  mg_callbacks callbacks{};
  callbacks.log_message = on_log;
  mg_init_data init{};
  init.callbacks = &callbacks;
  init.user_data = s.get();
  init.configuration_options = mg_options;
  char why[256] = {};
  mg_error_data err{};
  err.text = why;
  err.text_buffer_size = sizeof why;
  s->ctx_ = mg_start2(&init, &err);
  if (s->ctx_ == nullptr) {
    error = "view: cannot listen on " + listen + ": " + (why[0] != '\0' ? why : "unknown error");
    return nullptr;
  }
  mg_server_port ports[2] = {};
  if (mg_get_server_ports(s->ctx_, 2, ports) >= 1)
    s->port_ = static_cast<std::uint16_t>(ports[0].port);
  mg_set_request_handler(s->ctx_, "**", on_request, nullptr);
  mg_set_websocket_handler(s->ctx_, "/ws", on_ws_connect, on_ws_ready, on_ws_data, on_ws_close,
                           nullptr);
  s->feed_ = std::thread([p = s.get()] { p->feed_thread(); });
  return s;
}

ViewServer::ViewServer(const ViewOptions& options, std::string scene_json, Controls controls)
    : options_(options), scene_message_(std::move(scene_json)), controls_(std::move(controls)) {
  const double rate = options_.rate_hz > 0 && options_.rate_hz <= 60 ? options_.rate_hz : 60;
  period_ns_ = static_cast<std::int64_t>(1e9 / rate);
}

ViewServer::~ViewServer() { stop(); }

void ViewServer::stop() {
  if (stopping_.exchange(true)) return;
  if (feed_.joinable()) feed_.join();
  {
    std::lock_guard lock(clients_mutex_);
    for (auto& [conn, c] : clients_) {
      c->closed.store(true);
      c->queue.close();
    }
  }
  // mg_stop closes every connection; each close runs ws_close, which joins
  // that client's writer. civetweb's listening thread sees the stop only
  // when its poll returns, after up to 2 s when nobody connects: a
  // connection to our own port wakes it at once.
  if (ctx_ != nullptr) {
    std::atomic<bool> stopped{false};
    std::thread wake([this, &stopped] {
      while (!stopped.load()) {
        poke_listener(options_.address, port_);
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
    });
    mg_stop(ctx_);
    stopped.store(true);
    wake.join();
  }
  ctx_ = nullptr;
  // Any client civetweb did not close: its writer is done with the queue
  // closed; join it before the connection's memory is gone.
  std::map<const mg_connection*, std::shared_ptr<Client>> left;
  {
    std::lock_guard lock(clients_mutex_);
    left.swap(clients_);
  }
  for (auto& [conn, c] : left)
    if (c->writer.joinable()) c->writer.join();
}

std::string ViewServer::url() const {
  return "http://" + options_.address + ":" + std::to_string(port_) + "/";
}

void ViewServer::note_error(const std::string& reason) {
  std::lock_guard lock(error_mutex_);
  last_error_ = reason;
}

void ViewServer::offer_frame(const fusion::Frame& frame) {
  // One frame per period of frame time, the first at or after each due
  // time: 100 Hz frames give 60 a second, not every other one (50).
  if (frame.t_ns < next_due_ns_ && frame.t_ns >= next_due_ns_ - period_ns_) return;
  std::unique_lock lock(frame_mutex_, std::try_to_lock);
  if (!lock.owns_lock()) {
    frames_skipped_busy_.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  latest_ = frame;
  latest_fresh_ = true;
  // Behind by more than a period (a pause, a seek back): due again one
  // period from this frame.
  next_due_ns_ = frame.t_ns - next_due_ns_ > period_ns_ || frame.t_ns < next_due_ns_ - period_ns_
                     ? frame.t_ns + period_ns_
                     : next_due_ns_ + period_ns_;
}

void ViewServer::publish_status(std::string status_json) {
  std::lock_guard lock(status_mutex_);
  if (status_json == status_json_) return;
  status_json_ = std::move(status_json);
  ++status_version_;
}

void ViewServer::feed_thread() {
  auto next = std::chrono::steady_clock::now();
  std::uint64_t sent_status = 0;
  auto frame = std::make_unique<fusion::Frame>();
  while (!stopping_.load()) {
    next += std::chrono::nanoseconds(period_ns_);
    std::this_thread::sleep_until(next);
    // After a long stall, start again from now instead of catching up.
    if (const auto now = std::chrono::steady_clock::now(); now - next > std::chrono::seconds(1))
      next = now;
    bool fresh = false;
    {
      std::lock_guard lock(frame_mutex_);
      if (latest_fresh_) {
        *frame = latest_;
        latest_fresh_ = false;
        fresh = true;
      }
    }
    if (fresh) {
      broadcast(std::make_shared<const std::string>(encode_frame(*frame)));
      encoded_.fetch_add(1, std::memory_order_relaxed);
    }
    std::shared_ptr<const std::string> status;
    {
      std::lock_guard lock(status_mutex_);
      if (status_version_ != sent_status) {
        sent_status = status_version_;
        status = std::make_shared<const std::string>(encode_status(status_json_));
      }
    }
    if (status) broadcast(status);
  }
}

void ViewServer::broadcast(const std::shared_ptr<const std::string>& message) {
  std::lock_guard lock(clients_mutex_);
  for (auto& [conn, c] : clients_) c->queue.push(message);
}

std::size_t ViewServer::clients() const {
  std::lock_guard lock(clients_mutex_);
  return clients_.size();
}

std::vector<OutputStatus> ViewServer::status() const {
  std::vector<OutputStatus> out;
  OutputStatus self;
  self.name = "view " + url();
  self.frames = encoded_.load();
  self.errors = bad_requests_.load() + refused_clients_.load() + ignored_messages_.load();
  {
    std::lock_guard lock(error_mutex_);
    self.last_error = last_error_;
  }
  {
    std::lock_guard lock(clients_mutex_);
    self.dropped = gone_dropped_;
    for (const auto& [conn, c] : clients_) {
      OutputStatus o;
      o.name = "view:" + c->name;
      o.frames = c->sent.load();
      o.dropped = c->queue.dropped();
      o.errors = c->errors.load();
      if (c->failed.load()) o.last_error = "send failed or timed out; closing";
      self.dropped += o.dropped;
      out.push_back(std::move(o));
    }
  }
  out.insert(out.begin(), std::move(self));
  return out;
}

int ViewServer::ws_connect(const mg_connection* conn) {
  if (stopping_.load()) return 1;
  std::lock_guard lock(clients_mutex_);
  if (clients_.size() >= options_.max_clients) {
    refused_clients_.fetch_add(1);
    note_error("view client " + peer_of(conn) + " refused: already " +
               std::to_string(options_.max_clients) + " clients");
    return 1;  // civetweb answers without upgrading and closes
  }
  return 0;
}

void ViewServer::ws_ready(mg_connection* conn) {
  auto c = std::make_shared<Client>(conn, peer_of(conn),
                                    std::max<std::size_t>(2, options_.client_queue));
  // The scene and the newest status first, so the page can draw at once.
  c->queue.push(std::make_shared<const std::string>(scene_message_));
  {
    std::lock_guard lock(status_mutex_);
    c->queue.push(std::make_shared<const std::string>(encode_status(status_json_)));
  }
  const mg_request_info* ri = mg_get_request_info(conn);
  if (!limit_send_buffer(port_, ri->remote_addr, static_cast<std::uint16_t>(ri->remote_port),
                         kClientSendBufferBytes)) {
    spdlog::debug("view: client {}: send buffer left as the kernel sizes it", c->name);
  }
  c->writer = std::thread([raw = c.get()] { raw->run(); });
  spdlog::debug("view: client {} connected", c->name);
  std::lock_guard lock(clients_mutex_);
  clients_[conn] = std::move(c);
}

int ViewServer::ws_data(mg_connection* conn, int bits, const char* /*data*/, std::size_t len) {
  {
    std::lock_guard lock(clients_mutex_);
    const auto it = clients_.find(conn);
    if (it != clients_.end() && it->second->failed.load()) return 0;  // close it
  }
  const int opcode = bits & 0x0F;
  if (opcode == MG_WEBSOCKET_OPCODE_CONNECTION_CLOSE) return 0;
  if (opcode == MG_WEBSOCKET_OPCODE_PING || opcode == MG_WEBSOCKET_OPCODE_PONG) return 1;
  ignored_messages_.fetch_add(1);
  if (len > kMaxClientMessageBytes) {
    note_error("view client " + peer_of(conn) + ": message of " + std::to_string(len) +
               " bytes (at most " + std::to_string(kMaxClientMessageBytes) + "); closed");
    return 0;
  }
  return 1;  // the page sends nothing we act on: ignored, counted
}

void ViewServer::ws_close(const mg_connection* conn) {
  std::shared_ptr<Client> c;
  {
    std::lock_guard lock(clients_mutex_);
    const auto it = clients_.find(conn);
    if (it == clients_.end()) return;  // refused at connect
    c = it->second;
    clients_.erase(it);
    gone_dropped_ += c->queue.dropped();
  }
  c->closed.store(true);
  c->queue.close();
  if (c->writer.joinable()) c->writer.join();
  spdlog::debug("view: client {} gone ({} sent, {} dropped)", c->name, c->sent.load(),
                c->queue.dropped());
}

int ViewServer::handle_request(mg_connection* conn) {
  const mg_request_info* ri = mg_get_request_info(conn);
  const char* uri = ri->local_uri != nullptr ? ri->local_uri : "";
  const ViewRequest r =
      route_view_request(ri->request_method != nullptr ? ri->request_method : "", uri);
  switch (r.route) {
    case ViewRoute::page_file: return serve_file(conn, options_.page_dir, r.file);
    case ViewRoute::three_file: return serve_file(conn, options_.three_dir, r.file);
    case ViewRoute::status: {
      std::string body;
      {
        std::lock_guard lock(status_mutex_);
        body = status_json_;
      }
      send_json(conn, 200, body);
      return 200;
    }
    case ViewRoute::scene: send_json(conn, 200, scene_message_); return 200;
    case ViewRoute::calibrate: return serve_control(conn, controls_.calibrate, "calibration");
    case ViewRoute::reset_heading:
      return serve_control(conn, controls_.reset_heading, "heading reset");
    case ViewRoute::websocket:
      // A GET /ws that is not an upgrade (civetweb takes the upgrades).
      bad_requests_.fetch_add(1);
      mg_send_http_error(conn, 400, "%s", "/ws is a WebSocket: send an Upgrade request");
      return 400;
    case ViewRoute::method_not_allowed:
      bad_requests_.fetch_add(1);
      mg_send_http_error(conn, 405, "%s", "method not allowed here");
      return 405;
    case ViewRoute::bad_request:
      bad_requests_.fetch_add(1);
      note_error("view: bad request from " + peer_of(conn) + ": " + r.reason);
      mg_send_http_error(conn, 400, "%s", r.reason.c_str());
      return 400;
    case ViewRoute::not_found: break;
  }
  bad_requests_.fetch_add(1);
  mg_send_http_error(conn, 404, "%s", "not found");
  return 404;
}

int ViewServer::serve_file(mg_connection* conn, const std::string& folder,
                           const std::string& file) {
  const std::filesystem::path p = std::filesystem::path(folder) / file;
  std::error_code ec;
  if (!std::filesystem::is_regular_file(p, ec)) {
    bad_requests_.fetch_add(1);
    mg_send_http_error(conn, 404, "%s", "not found");
    return 404;
  }
  mg_send_mime_file(conn, p.c_str(), std::string(content_type_of(file)).c_str());
  return 200;
}

int ViewServer::serve_control(mg_connection* conn, const std::function<std::string()>& action,
                              const char* what) {
  const mg_request_info* ri = mg_get_request_info(conn);
  if (!is_loopback_address(ri->remote_addr)) {
    bad_requests_.fetch_add(1);
    const std::string why = std::string(what) +
                            " refused: control is accepted from this computer "
                            "(loopback) only, not from " +
                            ri->remote_addr;
    note_error("view: " + why);
    send_json(conn, 403, R"({"ok":false,"reason":)" + json_string(why) + "}");
    return 403;
  }
  const std::string refused = action ? action() : std::string(what) + " is not available here";
  if (!refused.empty()) {
    send_json(conn, 409, R"({"ok":false,"reason":)" + json_string(refused) + "}");
    return 409;
  }
  spdlog::info("view: {} started from {}", what, peer_of(conn));
  send_json(conn, 200, R"({"ok":true})");
  return 200;
}

}  // namespace demtrack::daemon
