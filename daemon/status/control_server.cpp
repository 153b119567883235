#include "daemon/status/control_server.hpp"

#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>

#include "daemon/status/unix_socket.hpp"

namespace demtrack::daemon {

namespace {

constexpr std::size_t kMaxRequest = 256;  // bytes, newline included
constexpr int kRequestTimeoutMs = 1000;   // a client that sends nothing is dropped

// Reads until a newline (excluded from the result), EOF or the timeout.
std::optional<std::string> read_line(int fd, int timeout_ms) {
  std::string line;
  char buf[kMaxRequest];
  while (line.size() < kMaxRequest) {
    pollfd p{fd, POLLIN, 0};
    const int r = ::poll(&p, 1, timeout_ms);
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) return std::nullopt;
    const ssize_t n = ::recv(fd, buf, kMaxRequest - line.size(), 0);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return std::nullopt;
    line.append(buf, static_cast<std::size_t>(n));
    if (const auto nl = line.find('\n'); nl != std::string::npos) return line.substr(0, nl);
  }
  return std::nullopt;  // too long
}

}  // namespace

std::string control_socket_path(const std::string& status_path) {
  constexpr std::string_view kSuffix = ".sock";
  if (status_path.ends_with(kSuffix)) {
    return status_path.substr(0, status_path.size() - kSuffix.size()) + "-control.sock";
  }
  return status_path + "-control";
}

std::unique_ptr<ControlServer> ControlServer::start(const std::string& path, Handler handler,
                                                    std::string& error) {
  // Owner only; the uid check in answer() covers the moment before the chmod.
  const UnixSocketServer::Options options{
      "control socket", "another demtrackd takes control requests at '" + path + "'", 0600, 8};
  std::unique_ptr<ControlServer> s(new ControlServer(std::move(handler)));
  s->socket_ = UnixSocketServer::start(
      path, options, [raw = s.get()](int client) { raw->answer(client); }, error);
  if (!s->socket_) return nullptr;
  return s;
}

ControlServer::ControlServer(Handler handler) : handler_(std::move(handler)) {}

void ControlServer::answer(int client) {
  ucred peer{};
  socklen_t len = sizeof peer;
  if (::getsockopt(client, SOL_SOCKET, SO_PEERCRED, &peer, &len) != 0 ||
      (peer.uid != ::geteuid() && peer.uid != 0)) {
    refused_.fetch_add(1);
    send_all(client, "refused only the daemon's own user may control it\n");
    return;
  }
  const std::optional<std::string> request = read_line(client, kRequestTimeoutMs);
  if (!request) {
    refused_.fetch_add(1);
    send_all(client, "refused no request line (at most 256 bytes) within 1 s\n");
    return;
  }
  std::string reply = handler_(*request);
  if (reply.empty() || reply.back() != '\n') reply += '\n';
  send_all(client, reply);
  answered_.fetch_add(1);
}

void ControlServer::stop() {
  if (socket_) socket_->stop();
}

ControlServer::~ControlServer() { stop(); }

std::optional<std::string> send_control_request(const std::string& path, std::string_view request,
                                                std::string& error, int timeout_ms) {
  sockaddr_un addr{};
  if (!make_unix_address(path, "control socket", addr, error)) return std::nullopt;
  int fd = -1;
  if (const int e = connect_unix(addr, fd); e != 0) {
    if (e == EACCES || e == EPERM) {
      error = "no permission for '" + path + "': only the daemon's own user may control it";
    } else {
      error = "no demtrackd takes control requests at '" + path + "' (" + errno_text(e) + ")";
    }
    return std::nullopt;
  }
  std::string line(request);
  line += '\n';
  if (!send_all(fd, line)) {
    error = "cannot send to '" + path + "': " + errno_text(errno);
    ::close(fd);
    return std::nullopt;
  }
  return read_to_end(fd, path, "answer", timeout_ms, error);
}

}  // namespace demtrack::daemon
