#include "daemon/status/control_server.hpp"

#include <poll.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <system_error>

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
  sockaddr_un addr{};
  if (!make_unix_address(path, "control socket", addr, error)) return nullptr;
  struct stat st {};
  if (::lstat(path.c_str(), &st) == 0) {
    if (!S_ISSOCK(st.st_mode)) {
      error = "control socket path '" + path + "' exists and is not a socket";
      return nullptr;
    }
    int fd = -1;
    const int e = connect_unix(addr, fd);
    if (e == 0) {
      ::close(fd);
      error = "another demtrackd takes control requests at '" + path + "'";
      return nullptr;
    }
    if (e != ECONNREFUSED || ::unlink(path.c_str()) != 0) {
      error = "cannot replace the stale control socket '" + path + "'";
      return nullptr;
    }
  }
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  if (fd < 0) {
    error = "cannot create the control socket: " + errno_text(errno);
    return nullptr;
  }
  // Owner only; the uid check below covers the moment before the chmod.
  if (::bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
    error = "cannot bind the control socket '" + path + "': " + errno_text(errno);
    ::close(fd);
    return nullptr;
  }
  if (::chmod(path.c_str(), 0600) != 0 || ::listen(fd, 8) != 0) {
    error = "cannot set up the control socket '" + path + "': " + errno_text(errno);
    ::close(fd);
    ::unlink(path.c_str());
    return nullptr;
  }
  const int wake = ::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK);
  if (wake < 0) {
    error = "cannot create an eventfd: " + errno_text(errno);
    ::close(fd);
    ::unlink(path.c_str());
    return nullptr;
  }
  std::unique_ptr<ControlServer> s(new ControlServer(path, fd, wake, std::move(handler)));
  s->thread_ = std::thread([raw = s.get()] { raw->serve(); });
  return s;
}

ControlServer::ControlServer(std::string path, int listen_fd, int wake_fd, Handler handler)
    : path_(std::move(path)),
      listen_fd_(listen_fd),
      wake_fd_(wake_fd),
      handler_(std::move(handler)) {}

void ControlServer::serve() {
  for (;;) {
    pollfd fds[2] = {{listen_fd_, POLLIN, 0}, {wake_fd_, POLLIN, 0}};
    if (::poll(fds, 2, -1) < 0) {
      if (errno == EINTR) continue;
      return;
    }
    if (fds[1].revents != 0) return;
    if ((fds[0].revents & POLLIN) == 0) continue;
    const int client = ::accept4(listen_fd_, nullptr, nullptr, SOCK_CLOEXEC);
    if (client < 0) continue;
    answer(client);
    ::close(client);
  }
}

void ControlServer::answer(int client) {
  const timeval timeout{1, 0};  // a client that does not read must not hold the thread
  ::setsockopt(client, SOL_SOCKET, SO_SNDTIMEO, &timeout, sizeof timeout);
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
  if (stopped_) return;
  stopped_ = true;
  const std::uint64_t one = 1;
  [[maybe_unused]] const auto n = ::write(wake_fd_, &one, sizeof one);
  if (thread_.joinable()) thread_.join();
  ::close(listen_fd_);
  ::close(wake_fd_);
  ::unlink(path_.c_str());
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
