// demtrackd's signals without work in signal handlers: SIGTERM, SIGINT
// and SIGHUP are blocked in every thread and read from a signalfd by the
// main loop, so shutdown and reload run as ordinary code.
//
// SIGPIPE is ignored in both programs (ignore_sigpipe()): a write to a
// pipe or socket whose reader left (`demtrackd 2>&1 | head -2`, a
// recording to a FIFO whose reader quit) then fails with EPIPE where it
// happens, is reported there and costs that output only, instead of
// killing the process.
#pragma once

#include <chrono>
#include <optional>

namespace demtrack::daemon {

/// Sets SIGPIPE to SIG_IGN for the whole process; call first in main().
/// False (errno set by sigaction) when that failed.
bool ignore_sigpipe() noexcept;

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
