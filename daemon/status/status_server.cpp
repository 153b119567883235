#include "daemon/status/status_server.hpp"

#include <poll.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <system_error>

#include "daemon/status/unix_socket.hpp"

namespace demtrack::daemon {

namespace {}  // namespace

std::string system_status_socket_path() { return "/run/demtrackd/demtrackd.sock"; }

std::string user_fallback_status_socket_path() {
  return "/tmp/demtrackd-" + std::to_string(::getuid()) + ".sock";
}

std::string default_status_socket_path() {
  // Read while the programs start, before any thread that could setenv().
  // NOLINTNEXTLINE(concurrency-mt-unsafe)
  const char* xdg = std::getenv("XDG_RUNTIME_DIR");
  if (xdg != nullptr && *xdg != '\0') return std::string(xdg) + "/demtrackd.sock";
  // The service's RuntimeDirectory exists only under systemd; a daemon
  // started by hand (or in CI, as root without a session) still serves.
  struct stat st {};
  if (::stat("/run/demtrackd", &st) == 0 && S_ISDIR(st.st_mode)) return system_status_socket_path();
  return user_fallback_status_socket_path();
}

std::unique_ptr<StatusServer> StatusServer::start(const std::string& path, std::string& error) {
  sockaddr_un addr{};
  if (!make_unix_address(path, "status socket", addr, error)) return nullptr;

  struct stat st {};
  if (::lstat(path.c_str(), &st) == 0) {
    if (!S_ISSOCK(st.st_mode)) {
      error = "status socket path '" + path +
              "' exists and is not a socket; remove it or choose another";
      return nullptr;
    }
    int fd = -1;
    const int e = connect_unix(addr, fd);
    if (e == 0) {
      ::close(fd);
      error = "another demtrackd is already serving status at '" + path + "'";
      return nullptr;
    }
    if (e != ECONNREFUSED) {
      error = "cannot check the existing status socket '" + path + "': " + errno_text(e);
      return nullptr;
    }
    // Nobody listens: left behind by a daemon that died.
    if (::unlink(path.c_str()) != 0) {
      error = "cannot remove the stale status socket '" + path + "': " + errno_text(errno);
      return nullptr;
    }
  }

  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  if (fd < 0) {
    error = "cannot create the status socket: " + errno_text(errno);
    return nullptr;
  }
  if (::bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
    error = "cannot bind the status socket '" + path + "': " + errno_text(errno);
    ::close(fd);
    return nullptr;
  }
  if (::chmod(path.c_str(), 0660) != 0 || ::listen(fd, 16) != 0) {
    error = "cannot set up the status socket '" + path + "': " + errno_text(errno);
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
  std::unique_ptr<StatusServer> s(new StatusServer(path, fd, wake));
  s->thread_ = std::thread([raw = s.get()] { raw->serve(); });
  return s;
}

StatusServer::StatusServer(std::string path, int listen_fd, int wake_fd)
    : path_(std::move(path)), listen_fd_(listen_fd), wake_fd_(wake_fd) {}

void StatusServer::publish(std::string json) {
  json += '\n';
  std::lock_guard lock(mutex_);
  document_.swap(json);
}

void StatusServer::serve() {
  for (;;) {
    pollfd fds[2] = {{listen_fd_, POLLIN, 0}, {wake_fd_, POLLIN, 0}};
    if (::poll(fds, 2, -1) < 0) {
      if (errno == EINTR) continue;
      return;
    }
    if (fds[1].revents != 0) return;
    if ((fds[0].revents & POLLIN) == 0) continue;
    const int client = ::accept4(listen_fd_, nullptr, nullptr, SOCK_CLOEXEC);
    if (client < 0) continue;  // EAGAIN (another wakeup took it), ECONNABORTED, EMFILE
    // A client that does not read must not hold the daemon's status up.
    const timeval timeout{1, 0};
    ::setsockopt(client, SOL_SOCKET, SO_SNDTIMEO, &timeout, sizeof timeout);
    std::string doc;
    {
      std::lock_guard lock(mutex_);
      doc = document_;
    }
    if (send_all(client, doc)) {
      served_.fetch_add(1);
    } else {
      failed_.fetch_add(1);
    }
    ::close(client);
  }
}

void StatusServer::stop() {
  if (stopped_) return;
  stopped_ = true;
  const std::uint64_t one = 1;
  [[maybe_unused]] const auto n = ::write(wake_fd_, &one, sizeof one);
  if (thread_.joinable()) thread_.join();
  ::close(listen_fd_);
  ::close(wake_fd_);
  ::unlink(path_.c_str());
}

StatusServer::~StatusServer() { stop(); }

bool StatusServer::served(const std::string& path) {
  sockaddr_un addr{};
  std::string error;
  if (!make_unix_address(path, "status socket", addr, error)) return false;
  int fd = -1;
  if (connect_unix(addr, fd) != 0) return false;
  ::close(fd);
  return true;
}

std::optional<std::string> fetch_status(const std::string& path, std::string& error,
                                        int timeout_ms) {
  sockaddr_un addr{};
  if (!make_unix_address(path, "status socket", addr, error)) return std::nullopt;
  int fd = -1;
  if (const int e = connect_unix(addr, fd); e != 0) {
    if (e == ENOENT || e == ECONNREFUSED) {
      error = "no daemon is serving status at '" + path + "' (" + errno_text(e) + ")";
    } else if (e == EACCES || e == EPERM) {
      error = "no permission for '" + path + "': add your user to group 'demtrack'";
    } else {
      error = "cannot connect to '" + path + "': " + errno_text(e);
    }
    return std::nullopt;
  }
  return read_to_end(fd, path, "status", timeout_ms, error);
}

}  // namespace demtrack::daemon
