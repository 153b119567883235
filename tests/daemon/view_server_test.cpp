// The live view's server (daemon/view/view_server.hpp) against raw
// sockets: files and routing, the WebSocket stream, and bad input —
// malformed HTTP, an oversized client frame, more clients than allowed,
// and a client that never reads while another one keeps receiving.
#include "daemon/view/view_server.hpp"

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <ifaddrs.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <charconv>
#include <chrono>
#include <cstring>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "daemon/view/view_messages.hpp"
#include "tests/source_root.hpp"

namespace demtrack::daemon {
namespace {

using namespace std::chrono_literals;

// Waits for a condition; bounded, so a broken server fails instead of hanging.
template <typename F>
bool eventually(F&& f, std::chrono::milliseconds limit = 10s) {
  const auto end = std::chrono::steady_clock::now() + limit;
  while (std::chrono::steady_clock::now() < end) {
    if (f()) return true;
    std::this_thread::sleep_for(10ms);
  }
  return f();
}

class Socket {
 public:
  explicit Socket(std::uint16_t port, int rcvbuf = 0, in_addr_t host = htonl(INADDR_LOOPBACK)) {
    fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    if (rcvbuf > 0) ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(port);
    a.sin_addr.s_addr = host;
    ok_ = ::connect(fd_, reinterpret_cast<const sockaddr*>(&a), sizeof a) == 0;
  }
  ~Socket() {
    if (fd_ >= 0) ::close(fd_);
  }
  Socket(const Socket&) = delete;
  Socket& operator=(const Socket&) = delete;
  bool ok() const { return ok_; }
  void send(const std::string& s) const {
    std::size_t at = 0;
    while (at < s.size()) {
      const ssize_t n = ::send(fd_, s.data() + at, s.size() - at, MSG_NOSIGNAL);
      if (n <= 0) return;
      at += static_cast<std::size_t>(n);
    }
  }
  // Reads what arrives within `wait` (until the peer closes or it goes quiet).
  std::string read_some(std::chrono::milliseconds wait = 2s) {
    std::string out;
    const auto end = std::chrono::steady_clock::now() + wait;
    while (std::chrono::steady_clock::now() < end) {
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 50) <= 0) {
        if (!out.empty()) break;
        continue;
      }
      char buf[65536];
      const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
      if (n <= 0) {
        closed_ = true;
        break;
      }
      out.append(buf, static_cast<std::size_t>(n));
    }
    return out;
  }
  // Reads exactly n bytes (false when the peer closed first or time ran out).
  bool read_exact(std::string& out, std::size_t n, std::chrono::milliseconds wait = 5s) {
    const auto end = std::chrono::steady_clock::now() + wait;
    while (out.size() < n && std::chrono::steady_clock::now() < end) {
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 50) <= 0) continue;
      char buf[65536];
      const ssize_t got = ::recv(fd_, buf, std::min(sizeof buf, n - out.size()), 0);
      if (got <= 0) {
        closed_ = true;
        return false;
      }
      out.append(buf, static_cast<std::size_t>(got));
    }
    return out.size() == n;
  }
  bool closed() const { return closed_; }
  // True once the peer has closed (reads the rest).
  bool wait_closed(std::chrono::milliseconds wait = 10s) {
    const auto end = std::chrono::steady_clock::now() + wait;
    while (!closed_ && std::chrono::steady_clock::now() < end) read_some(100ms);
    return closed_;
  }

 private:
  int fd_ = -1;
  bool ok_ = false;
  bool closed_ = false;
};

std::string http_get(std::uint16_t port, const std::string& path, const std::string& method = "GET",
                     in_addr_t host = htonl(INADDR_LOOPBACK)) {
  Socket s(port, 0, host);
  s.send(method + " " + path +
         " HTTP/1.1\r\nHost: x\r\nConnection: close\r\nContent-Length: 0\r\n\r\n");
  std::string out;
  while (!s.closed()) out += s.read_some(3s);
  return out;
}

int status_code(const std::string& response) {
  int code = 0;
  if (response.size() > 12) std::from_chars(response.data() + 9, response.data() + 12, code);
  return code;
}

// The RFC 6455 opening handshake (the key is the RFC's example).
bool ws_handshake(Socket& s) {
  s.send(
      "GET /ws HTTP/1.1\r\nHost: x\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
      "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\r\n");
  std::string head;
  while (head.find("\r\n\r\n") == std::string::npos) {
    std::string more;
    if (!s.read_exact(more, 1)) return false;
    head += more;
  }
  return head.starts_with("HTTP/1.1 101") &&
         head.find("s3pPLMBiTxaQ9kYGzzhZRbK+xOo=") != std::string::npos;
}

// One server frame's payload (servers do not mask); nullopt on close/timeout.
std::optional<std::string> ws_read(Socket& s, int* opcode = nullptr) {
  std::string h;
  if (!s.read_exact(h, 2)) return std::nullopt;
  std::uint64_t len = static_cast<unsigned char>(h[1]) & 0x7F;
  if (opcode != nullptr) *opcode = static_cast<unsigned char>(h[0]) & 0x0F;
  std::string ext;
  if (len == 126) {
    if (!s.read_exact(ext, 2)) return std::nullopt;
    len = (static_cast<std::uint64_t>(static_cast<unsigned char>(ext[0])) << 8) |
          static_cast<unsigned char>(ext[1]);
  } else if (len == 127) {
    if (!s.read_exact(ext, 8)) return std::nullopt;
    len = 0;
    for (const char c : ext) len = (len << 8) | static_cast<unsigned char>(c);
  }
  std::string payload;
  if (!s.read_exact(payload, len)) return std::nullopt;
  return payload;
}

// Reads frames until a text message of `type` (skipping pings and others).
std::optional<std::string> ws_read_type(Socket& s, const std::string& type) {
  for (int i = 0; i < 200; ++i) {
    int op = 0;
    auto m = ws_read(s, &op);
    if (!m) return std::nullopt;
    if (op == 1 && m->starts_with(R"({"type":")" + type + "\"")) return m;
  }
  return std::nullopt;
}

// A masked client frame header announcing `len` payload bytes.
std::string ws_client_header(std::uint64_t len, int opcode = 1) {
  std::string h;
  h += static_cast<char>(0x80 | opcode);
  if (len < 126) {
    h += static_cast<char>(0x80 | len);
  } else if (len < 65536) {
    h += static_cast<char>(0x80 | 126);
    h += static_cast<char>(len >> 8);
    h += static_cast<char>(len & 0xFF);
  } else {
    h += static_cast<char>(0x80 | 127);
    for (int i = 7; i >= 0; --i) h += static_cast<char>((len >> (8 * i)) & 0xFF);
  }
  h += std::string("\x01\x02\x03\x04", 4);  // mask
  return h;
}

fusion::Frame frame_at(std::int64_t t_ns, std::uint64_t seq) {
  fusion::Frame f;
  f.t_ns = t_ns;
  f.seq = seq;
  return f;
}

class ViewServerTest : public ::testing::Test {
 protected:
  void start(ViewOptions o = {}, ViewServer::Controls c = {}) {
    o.port = 0;
    o.page_dir = test::source_root() + "/daemon/view/page";
    std::string error;
    server_ = ViewServer::start(o, R"({"type":"scene","joints":[]})", std::move(c), error);
    ASSERT_TRUE(server_) << error;
    port_ = server_->port();
    ASSERT_NE(port_, 0);
    // The pipeline: frames at 1 kHz of frame time, for as long as the test runs.
    feeding_ = std::thread([this] {
      std::uint64_t seq = 0;
      while (!stop_feeding_.load()) {
        ++seq;
        server_->offer_frame(frame_at(static_cast<std::int64_t>(seq) * 1'000'000, seq));
        offered_.store(seq);
        std::this_thread::sleep_for(1ms);
      }
    });
  }
  void TearDown() override {
    stop_feeding_.store(true);
    if (feeding_.joinable()) feeding_.join();
    if (server_) server_->stop();
  }
  OutputStatus client_status(std::size_t k) const {
    const auto all = server_->status();
    return k + 1 < all.size() ? all[k + 1] : OutputStatus{};
  }
  std::unique_ptr<ViewServer> server_;
  std::uint16_t port_ = 0;
  std::thread feeding_;
  std::atomic<bool> stop_feeding_{false};
  std::atomic<std::uint64_t> offered_{0};
};

TEST_F(ViewServerTest, ServesThePageAndRefusesWhatIsNotOurs) {
  start();
  const std::string page = http_get(port_, "/");
  EXPECT_EQ(status_code(page), 200) << page.substr(0, 200);
  EXPECT_NE(page.find("text/html"), std::string::npos);
  EXPECT_NE(page.find("three/three.min.js"), std::string::npos);
  EXPECT_EQ(status_code(http_get(port_, "/view.js")), 200);
  EXPECT_EQ(status_code(http_get(port_, "/nothing.js")), 404);
  // civetweb removes dot segments before we see the path: this asks for
  // /etc/passwd, which the flat page folder does not have.
  const std::string escape = http_get(port_, "/three/../../../etc/passwd");
  EXPECT_EQ(status_code(escape), 404);
  EXPECT_EQ(escape.find("root:"), std::string::npos);
  EXPECT_EQ(status_code(http_get(port_, "/.hidden")), 400);
  EXPECT_EQ(status_code(http_get(port_, "/api/calibrate")), 405);
  EXPECT_EQ(status_code(http_get(port_, "/ws")), 400);  // not an upgrade
  server_->publish_status(R"({"frames":7})");
  const std::string status = http_get(port_, "/api/status");
  EXPECT_EQ(status_code(status), 200);
  EXPECT_NE(status.find(R"({"frames":7})"), std::string::npos);
  EXPECT_GE(server_->status().front().errors, 5U) << "bad requests are counted";
}

TEST_F(ViewServerTest, MalformedHttpIsAnsweredAndTheServerGoesOn) {
  start();
  for (const std::string& junk :
       {std::string("\x16\x03\x01\x02\x00\x01\x00\x01\xfc\x03\x03", 11),  // a TLS hello
        std::string("GARBAGE\r\n\r\n"), std::string("GET / HTTP/9.9\r\n\r\n"),
        std::string("GET /") + std::string(20000, 'a') + " HTTP/1.1\r\n\r\n",
        std::string("GET / HTTP/1.1\r\nHost: x\r\nContent-Length: -5\r\n\r\n"),
        std::string("GET / HTTP/1.1\r\n") + std::string(40000, 'h') + "\r\n\r\n",
        std::string("\r\n\r\n\r\n"), std::string(100, '\0')}) {
    Socket s(port_);
    ASSERT_TRUE(s.ok());
    s.send(junk);
    s.wait_closed(5s);  // answered (an error status) or closed; never hangs
  }
  // Half a request, then nothing: the server times it out and goes on.
  Socket idle(port_);
  idle.send("GET / HTTP/1.1\r\nHo");
  EXPECT_EQ(status_code(http_get(port_, "/")), 200) << "still serving after bad input";
  Socket ws(port_);
  ASSERT_TRUE(ws_handshake(ws));
  EXPECT_TRUE(ws_read_type(ws, "frame").has_value()) << "still streaming after bad input";
}

TEST_F(ViewServerTest, StreamsSceneStatusAndFramesAtTheViewsRate) {
  ViewOptions o;
  o.rate_hz = 30;
  start(o);
  server_->publish_status(R"({"frames":1})");
  Socket ws(port_);
  ASSERT_TRUE(ws_handshake(ws));
  int op = 0;
  const auto first = ws_read(ws, &op);
  ASSERT_TRUE(first);
  EXPECT_EQ(*first, R"({"type":"scene","joints":[]})");
  EXPECT_TRUE(ws_read_type(ws, "status").has_value());
  // Frames are decimated to the view's rate by frame time: 1 kHz of frames
  // → consecutive messages about 1/30 s of frame time apart, not 1 ms.
  auto a = ws_read_type(ws, "frame");
  auto b = ws_read_type(ws, "frame");
  ASSERT_TRUE(a && b);
  const auto seq = [](const std::string& m) {
    const auto at = m.find("\"seq\":");
    return std::stoull(m.substr(at + 6));
  };
  EXPECT_GE(seq(*b) - seq(*a), 25U) << *a << "\n" << *b;
  EXPECT_TRUE(eventually([&] { return server_->clients() == 1; }));
  const OutputStatus me = client_status(0);
  EXPECT_TRUE(me.name.starts_with("view:127.0.0.1:")) << me.name;
}

TEST_F(ViewServerTest, OversizedClientFrameClosesThatClientOnly) {
  start();
  Socket other(port_);
  ASSERT_TRUE(ws_handshake(other));
  Socket bad(port_);
  ASSERT_TRUE(ws_handshake(bad));
  // 64 KiB of text (we accept at most 1 KiB from a client).
  bad.send(ws_client_header(65536) + std::string(65536, 'x'));
  EXPECT_TRUE(bad.wait_closed()) << "an oversized message closes its client";
  // A frame that announces 2^62 bytes and sends none.
  Socket huge(port_);
  ASSERT_TRUE(ws_handshake(huge));
  huge.send(ws_client_header(1ULL << 62));
  EXPECT_TRUE(huge.wait_closed(15s)) << "an impossible length closes its client";
  EXPECT_TRUE(ws_read_type(other, "frame").has_value()) << "the other client still streams";
  EXPECT_GE(server_->status().front().errors, 1U);
  EXPECT_NE(server_->status().front().last_error, "");
}

TEST_F(ViewServerTest, MoreClientsThanAllowedAreRefusedAndCounted) {
  ViewOptions o;
  o.max_clients = 2;
  start(o);
  Socket a(port_), b(port_);
  ASSERT_TRUE(ws_handshake(a));
  ASSERT_TRUE(ws_handshake(b));
  ASSERT_TRUE(eventually([&] { return server_->clients() == 2; }));
  Socket c(port_);
  EXPECT_FALSE(ws_handshake(c)) << "the third client is not upgraded";
  EXPECT_EQ(server_->clients(), 2U);
  EXPECT_NE(server_->status().front().last_error.find("refused"), std::string::npos);
  EXPECT_TRUE(ws_read_type(a, "frame").has_value());
}

TEST_F(ViewServerTest, AClientThatNeverReadsLosesItsOwnFramesOnly) {
  ViewOptions o;
  o.client_queue = 4;
  start(o);
  Socket stuck(port_, 4096);  // a small receive buffer, and never read
  ASSERT_TRUE(ws_handshake(stuck));
  Socket reader(port_);
  ASSERT_TRUE(ws_handshake(reader));
  ASSERT_TRUE(eventually([&] { return server_->clients() == 2; }));
  // The stuck client's writer blocks (its kernel send buffer is bounded),
  // its queue overflows and drops the oldest, counted; the reader keeps
  // getting fresh frames.
  std::uint64_t got = 0;
  const auto start_t = std::chrono::steady_clock::now();
  bool stuck_lost = false;
  while (std::chrono::steady_clock::now() - start_t < 20s && !(stuck_lost && got > 60)) {
    if (ws_read_type(reader, "frame")) ++got;
    const auto all = server_->status();
    stuck_lost = all.front().dropped > 0;
  }
  EXPECT_TRUE(stuck_lost) << "the client that never reads loses frames, counted";
  EXPECT_GT(got, 60U) << "the reading client kept streaming";
  EXPECT_GT(offered_.load(), 0U);
}

TEST_F(ViewServerTest, ManyIdleConnectionsDoNotStopTheStream) {
  start();
  Socket ws(port_);
  ASSERT_TRUE(ws_handshake(ws));
  std::vector<std::unique_ptr<Socket>> idle;
  // 150: within civetweb's listen backlog (200), so each connect returns
  // at once instead of waiting for the kernel's SYN retry.
  for (int i = 0; i < 150; ++i) {
    idle.push_back(std::make_unique<Socket>(port_));
    if (i % 3 == 0) idle.back()->send("GET / HTTP/1.1\r\n");  // a request that never ends
  }
  // They hold civetweb's workers (each until its request times out), not
  // the feed or the writers: the connected client keeps streaming (its
  // queue holds 8, so most of these 30 are sent while the others wait).
  for (int i = 0; i < 30; ++i) ASSERT_TRUE(ws_read_type(ws, "frame").has_value()) << i;
  idle.clear();

  EXPECT_TRUE(eventually([&] { return status_code(http_get(port_, "/api/status")) == 200; }, 15s))
      << "answers again once they are gone";
}

TEST_F(ViewServerTest, ControlFromLoopbackRunsTheActionOrSaysWhyNot) {
  std::atomic<int> calls{0};
  ViewServer::Controls c;
  c.calibrate = [&] {
    return ++calls == 1 ? std::string() : std::string("a calibration is running (step 1 of 8)");
  };
  start({}, c);
  const std::string first = http_get(port_, "/api/calibrate", "POST");
  EXPECT_EQ(status_code(first), 200) << first;
  EXPECT_NE(first.find(R"({"ok":true})"), std::string::npos);
  const std::string second = http_get(port_, "/api/calibrate", "POST");
  EXPECT_EQ(status_code(second), 409);
  EXPECT_NE(second.find("a calibration is running (step 1 of 8)"), std::string::npos);
  // No action wired: refused with the reason, not a crash.
  const std::string reset = http_get(port_, "/api/reset-heading", "POST");
  EXPECT_EQ(status_code(reset), 409);
  EXPECT_NE(reset.find("not available"), std::string::npos);
  EXPECT_EQ(calls.load(), 2);
}

TEST_F(ViewServerTest, StopClosesConnectedClients) {
  start();
  Socket reading(port_);
  ASSERT_TRUE(ws_handshake(reading));
  Socket stuck(port_, 4096);
  ASSERT_TRUE(ws_handshake(stuck));
  ASSERT_TRUE(eventually([&] { return server_->clients() == 2; }));
  ASSERT_TRUE(ws_read_type(reading, "frame").has_value());
  stop_feeding_.store(true);
  feeding_.join();
  server_->stop();
  EXPECT_EQ(server_->clients(), 0U);
  EXPECT_TRUE(reading.wait_closed()) << "stop() closes the connection";
}

// This machine's first IPv4 address that is not loopback (network byte order).
std::optional<in_addr_t> non_loopback_address() {
  ifaddrs* list = nullptr;
  if (::getifaddrs(&list) != 0) return std::nullopt;
  std::optional<in_addr_t> found;
  for (ifaddrs* i = list; i != nullptr && !found; i = i->ifa_next) {
    if (i->ifa_addr == nullptr || i->ifa_addr->sa_family != AF_INET) continue;
    const in_addr_t a = reinterpret_cast<const sockaddr_in*>(i->ifa_addr)->sin_addr.s_addr;
    if ((ntohl(a) >> 24) != 127) found = a;
  }
  ::freeifaddrs(list);
  return found;
}

TEST_F(ViewServerTest, ControlFromAnotherAddressIsRefusedWithTheReason) {
  const auto remote = non_loopback_address();
  if (!remote) GTEST_SKIP() << "no IPv4 address but loopback on this machine";
  std::atomic<int> calls{0};
  ViewServer::Controls c;
  c.calibrate = [&] {
    ++calls;
    return std::string();
  };
  ViewOptions o;
  o.address = "0.0.0.0";  // every interface: the page is served, control is not
  start(o, c);
  EXPECT_EQ(status_code(http_get(port_, "/", "GET", *remote)), 200);
  const std::string refused = http_get(port_, "/api/calibrate", "POST", *remote);
  EXPECT_EQ(status_code(refused), 403) << refused;
  EXPECT_NE(refused.find("loopback"), std::string::npos) << refused;
  EXPECT_EQ(calls.load(), 0);
  EXPECT_EQ(status_code(http_get(port_, "/api/calibrate", "POST")), 200) << "loopback still may";
  EXPECT_EQ(calls.load(), 1);
}

TEST(ViewServerStart, SaysWhyItCannotStart) {
  std::string error;
  ViewOptions o;
  o.port = 0;
  o.page_dir = "/nonexistent";
  EXPECT_FALSE(ViewServer::start(o, "{}", {}, error));
  EXPECT_NE(error.find("no index.html"), std::string::npos) << error;
  o.page_dir = test::source_root() + "/daemon/view/page";
  auto first = ViewServer::start(o, "{}", {}, error);
  ASSERT_TRUE(first) << error;
  o.port = first->port();
  EXPECT_FALSE(ViewServer::start(o, "{}", {}, error)) << "the port is taken";
  EXPECT_NE(error.find("cannot listen on 127.0.0.1:" + std::to_string(o.port)), std::string::npos)
      << error;
}

}  // namespace
}  // namespace demtrack::daemon
