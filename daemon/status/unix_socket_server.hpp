// A listening Unix-domain stream socket served by a thread of its own:
// what the status socket and the control socket share. The socket file is
// created with `mode`; a stale one a dead daemon left is replaced, a live
// one or a file of another kind is refused. Each client is handed to
// `on_client` on the server's thread and closed after it returns.
#pragma once

#include <sys/types.h>

#include <functional>
#include <memory>
#include <string>
#include <thread>

namespace demtrack::daemon {

class UnixSocketServer {
 public:
  using OnClient = std::function<void(int client_fd)>;

  struct Options {
    std::string what;    ///< "status socket": how messages name it
    std::string busy;    ///< the error when a live daemon already listens there
    mode_t mode = 0600;  ///< of the socket file
    int backlog = 8;     ///< listen()'s
  };

  /// nullptr with `error` (naming the OS error) on failure.
  static std::unique_ptr<UnixSocketServer> start(const std::string& path, const Options& options,
                                                 OnClient on_client, std::string& error);

  /// Stops the thread and removes the socket file; idempotent.
  void stop();
  ~UnixSocketServer();
  UnixSocketServer(const UnixSocketServer&) = delete;
  UnixSocketServer& operator=(const UnixSocketServer&) = delete;

  const std::string& path() const { return path_; }

 private:
  UnixSocketServer(std::string path, int listen_fd, int wake_fd, OnClient on_client);
  void serve();

  std::string path_;
  int listen_fd_ = -1;
  int wake_fd_ = -1;  // eventfd: stop() wakes the poll
  OnClient on_client_;
  std::thread thread_;
  bool stopped_ = false;
};

}  // namespace demtrack::daemon
