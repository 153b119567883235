// demtrackd's signals without work in signal handlers: SIGTERM, SIGINT
// and SIGHUP are blocked in every thread and read from a signalfd by the
// main loop, so shutdown and reload run as ordinary code.
#pragma once

#include <chrono>
#include <optional>

namespace demtrack::daemon {

enum class SignalRequest { none = 0, stop, reload };

class SignalWatcher {
 public:
  /// Blocks SIGTERM, SIGINT and SIGHUP in the calling thread (call before
  /// any thread starts, so every thread inherits the mask) and opens the
  /// signalfd. ok() false when that failed (errno text in error()).
  SignalWatcher();
  ~SignalWatcher();  ///< closes the fd and restores the old mask
  SignalWatcher(const SignalWatcher&) = delete;
  SignalWatcher& operator=(const SignalWatcher&) = delete;

  bool ok() const { return fd_ >= 0; }
  /// Waits up to `timeout` for a signal: stop (SIGTERM, SIGINT), reload
  /// (SIGHUP) or none.
  SignalRequest wait(std::chrono::milliseconds timeout);
  /// The number of the last signal read (for the log).
  int last_signal() const { return last_; }

 private:
  int fd_ = -1;
  int last_ = 0;
  unsigned char old_mask_[128] = {};  // sigset_t, kept opaque here
};

}  // namespace demtrack::daemon
