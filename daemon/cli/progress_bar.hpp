// Feedback on long work: a one-line progress bar on stderr when stderr is
// a terminal (quiet otherwise, so scripts and logs get only the summary),
// and Ctrl-C turned into a request the command answers with a summary.
#pragma once

#include <chrono>
#include <cstdint>
#include <ostream>
#include <string>
#include <string_view>

namespace demtrack::daemon {

/// Exit code of a command ended by SIGINT or SIGTERM (128 + SIGINT, as a
/// shell reports a process Ctrl-C killed); the command prints its summary first.
inline constexpr int kExitInterrupted = 130;

/// "12.3 s" for `ns` nanoseconds.
std::string seconds_of(std::int64_t ns);

/// True when stderr is a terminal.
bool stderr_is_terminal();

/// "[#####.....]  42%  <detail>", redrawn in place at most 4 times a second.
class ProgressBar {
 public:
  /// `enabled` false: every call is a no-op (no terminal).
  ProgressBar(std::ostream& err, std::string label, bool enabled);
  ~ProgressBar();  ///< finish() if it was drawn and not finished
  ProgressBar(const ProgressBar&) = delete;
  ProgressBar& operator=(const ProgressBar&) = delete;

  /// `fraction` of the work done (clamped to 0..1) and what it means.
  void update(double fraction, std::string_view detail);
  /// Draws the final state (100% unless `fraction` says less) and ends the line.
  void finish(double fraction, std::string_view detail);
  bool enabled() const { return enabled_; }

 private:
  void draw(double fraction, std::string_view detail);
  std::ostream& err_;
  std::string label_;
  bool enabled_;
  bool drawn_ = false;
  bool finished_ = false;
  std::chrono::steady_clock::time_point last_{};
};

/// While alive, SIGINT and SIGTERM set a flag instead of ending the
/// process (the previous handlers come back on destruction). One at a time.
class InterruptRequest {
 public:
  InterruptRequest();
  ~InterruptRequest();
  InterruptRequest(const InterruptRequest&) = delete;
  InterruptRequest& operator=(const InterruptRequest&) = delete;
  /// A signal arrived since construction.
  static bool requested();
  /// Which one (0 = none).
  static int signal_number();
};

}  // namespace demtrack::daemon
