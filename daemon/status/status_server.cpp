#include "daemon/status/status_server.hpp"

#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>

#include "daemon/status/unix_socket.hpp"

namespace demtrack::daemon {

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
  const UnixSocketServer::Options options{
      "status socket", "another demtrackd is already serving status at '" + path + "'", 0660, 16};
  std::unique_ptr<StatusServer> s(new StatusServer());
  s->socket_ = UnixSocketServer::start(
      path, options, [raw = s.get()](int client) { raw->answer(client); }, error);
  if (!s->socket_) return nullptr;
  return s;
}

void StatusServer::publish(std::string json) {
  json += '\n';
  std::lock_guard lock(mutex_);
  document_.swap(json);
}

void StatusServer::answer(int client) {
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
}

void StatusServer::stop() {
  if (socket_) socket_->stop();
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
