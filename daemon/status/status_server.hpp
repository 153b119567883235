// The daemon's status endpoint: a Unix stream socket that hands every
// connecting client the latest status JSON document (followed by one
// newline) and closes the connection. Clients need not send anything.
//
// The socket file is created with mode 0660 (owner and group "demtrack"
// may read the status) and removed by stop(). A socket file left behind
// by a daemon that died is replaced; one that a live daemon still
// answers on is a clear error, never stolen.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include "daemon/status/unix_socket_server.hpp"

namespace demtrack::daemon {

/// Where the system service serves: /run/demtrackd/demtrackd.sock (the
/// systemd unit's RuntimeDirectory, packaging/systemd/demtrackd.service).
std::string system_status_socket_path();
/// /tmp/demtrackd-<uid>.sock: where a hand-started daemon without
/// XDG_RUNTIME_DIR and without the service's /run/demtrackd serves.
std::string user_fallback_status_socket_path();
/// The daemon's default (status.socket = ""): $XDG_RUNTIME_DIR/demtrackd.sock,
/// else system_status_socket_path() when /run/demtrackd exists, else
/// user_fallback_status_socket_path().
std::string default_status_socket_path();

class StatusServer {
 public:
  /// Listens at `path` and starts the serving thread. nullptr with
  /// `error` set when the path is too long, is another kind of file, a
  /// live daemon serves it, or the socket cannot be created.
  static std::unique_ptr<StatusServer> start(const std::string& path, std::string& error);

  /// True when a live daemon accepts connections at `path` (another
  /// demtrackd runs with this status socket).
  static bool served(const std::string& path);

  /// The document every later connection receives (whole, never torn).
  void publish(std::string json);

  /// Stops the thread and removes the socket file; idempotent.
  void stop();
  ~StatusServer();

  const std::string& path() const { return socket_->path(); }
  /// Connections answered so far.
  std::uint64_t served() const { return served_.load(); }
  /// Connections whose client went away before reading everything.
  std::uint64_t failed() const { return failed_.load(); }

  StatusServer(const StatusServer&) = delete;
  StatusServer& operator=(const StatusServer&) = delete;

 private:
  StatusServer() = default;
  void answer(int client);

  std::mutex mutex_;
  std::string document_ = "{}";
  std::atomic<std::uint64_t> served_{0};
  std::atomic<std::uint64_t> failed_{0};
  std::unique_ptr<UnixSocketServer> socket_;  // last: stopped before the rest goes
};

/// Client side: connects to `path` and reads the document (without the
/// trailing newline). nullopt with `error` ("no daemon is serving status
/// at P (connection refused)", "no permission for P: ...") on failure.
/// Gives up after `timeout_ms` without data.
std::optional<std::string> fetch_status(const std::string& path, std::string& error,
                                        int timeout_ms = 2000);

}  // namespace demtrack::daemon
