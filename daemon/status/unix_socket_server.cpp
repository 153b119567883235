#include "daemon/status/unix_socket_server.hpp"

#include <poll.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>

#include "daemon/status/unix_socket.hpp"

namespace demtrack::daemon {

std::unique_ptr<UnixSocketServer> UnixSocketServer::start(const std::string& path,
                                                          const Options& options,
                                                          OnClient on_client, std::string& error) {
  sockaddr_un addr{};
  if (!make_unix_address(path, options.what, addr, error)) return nullptr;
  struct stat st {};
  if (::lstat(path.c_str(), &st) == 0) {
    if (!S_ISSOCK(st.st_mode)) {
      error = options.what + " path '" + path +
              "' exists and is not a socket; remove it or choose another";
      return nullptr;
    }
    int fd = -1;
    const int e = connect_unix(addr, fd);
    if (e == 0) {
      ::close(fd);
      error = options.busy;
      return nullptr;
    }
    if (e != ECONNREFUSED) {
      error = "cannot check the existing " + options.what + " '" + path + "': " + errno_text(e);
      return nullptr;
    }
    // Nobody listens: left behind by a daemon that died.
    if (::unlink(path.c_str()) != 0) {
      error = "cannot remove the stale " + options.what + " '" + path + "': " + errno_text(errno);
      return nullptr;
    }
  }

  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  if (fd < 0) {
    error = "cannot create the " + options.what + ": " + errno_text(errno);
    return nullptr;
  }
  if (::bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
    error = "cannot bind the " + options.what + " '" + path + "': " + errno_text(errno);
    ::close(fd);
    return nullptr;
  }
  if (::chmod(path.c_str(), options.mode) != 0 || ::listen(fd, options.backlog) != 0) {
    error = "cannot set up the " + options.what + " '" + path + "': " + errno_text(errno);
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
  std::unique_ptr<UnixSocketServer> s(new UnixSocketServer(path, fd, wake, std::move(on_client)));
  s->thread_ = std::thread([raw = s.get()] { raw->serve(); });
  return s;
}

UnixSocketServer::UnixSocketServer(std::string path, int listen_fd, int wake_fd, OnClient on_client)
    : path_(std::move(path)),
      listen_fd_(listen_fd),
      wake_fd_(wake_fd),
      on_client_(std::move(on_client)) {}

void UnixSocketServer::serve() {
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
    // A client that does not read must not hold the thread.
    const timeval timeout{1, 0};
    ::setsockopt(client, SOL_SOCKET, SO_SNDTIMEO, &timeout, sizeof timeout);
    on_client_(client);
    ::close(client);
  }
}

void UnixSocketServer::stop() {
  if (stopped_) return;
  stopped_ = true;
  const std::uint64_t one = 1;
  [[maybe_unused]] const auto n = ::write(wake_fd_, &one, sizeof one);
  if (thread_.joinable()) thread_.join();
  ::close(listen_fd_);
  ::close(wake_fd_);
  ::unlink(path_.c_str());
}

UnixSocketServer::~UnixSocketServer() { stop(); }

}  // namespace demtrack::daemon
