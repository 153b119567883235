// The daemon's control endpoint, beside the status socket: a Unix stream
// socket that takes one request line from a client, answers it and closes
// the connection. What `demtrack calibrate` uses to run the plan on the
// running demtrackd instead of opening the devices itself.
//
// Protocol (text, '\n'-terminated request of at most 256 bytes, answer
// read to EOF):
//   request  "calibrate <plan>"   (fusion::CalibrationPlan::named names)
//   answer   "ok" | "refused <reason>"      (one calibration at a time)
//   request  "calibration"
//   answer   "ok\n<calibration file text>" | "refused <reason>"
// Anything else is answered "refused unknown request ...". The handler
// gives the answer; the server only frames it.
//
// Only the daemon's own user (and root) may control it: the socket file
// has mode 0600 and every connection's SO_PEERCRED uid is checked (a
// refused peer gets "refused ..." and is counted). Unix sockets are local,
// so control never comes from the network. A client that sends nothing
// for a second, or more than 256 bytes without a newline, is dropped.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "daemon/status/unix_socket_server.hpp"

namespace demtrack::daemon {

/// The control socket beside status socket `status_path`: its name with
/// ".sock" replaced by "-control.sock" (demtrackd.sock → demtrackd-control.sock),
/// or "-control" appended.
std::string control_socket_path(const std::string& status_path);

class ControlServer {
 public:
  using Handler = std::function<std::string(std::string_view request)>;

  /// Listens at `path` (a stale socket file is replaced, a live one or
  /// another kind of file is an error) and serves requests with
  /// `handler` on its own thread. nullptr with `error` on failure.
  static std::unique_ptr<ControlServer> start(const std::string& path, Handler handler,
                                              std::string& error);

  /// Stops the thread and removes the socket file; idempotent.
  void stop();
  ~ControlServer();
  ControlServer(const ControlServer&) = delete;
  ControlServer& operator=(const ControlServer&) = delete;

  const std::string& path() const { return socket_->path(); }
  std::uint64_t answered() const { return answered_.load(); }
  /// Connections refused: another user, a request too long or never sent.
  std::uint64_t refused() const { return refused_.load(); }

 private:
  explicit ControlServer(Handler handler);
  void answer(int client);

  Handler handler_;
  std::atomic<std::uint64_t> answered_{0};
  std::atomic<std::uint64_t> refused_{0};
  std::unique_ptr<UnixSocketServer> socket_;  // last: stopped before the rest goes
};

/// Client side: sends `request` to the control socket at `path` and
/// returns the whole answer. nullopt with `error` when no daemon listens
/// there ("no demtrackd takes control requests at P (...)"), permission is
/// denied, or no answer comes within `timeout_ms`.
std::optional<std::string> send_control_request(const std::string& path, std::string_view request,
                                                std::string& error, int timeout_ms = 5000);

}  // namespace demtrack::daemon
