// What demtrackd runs: load the configuration, build and start the
// station, serve the status (Unix socket JSON, terminal view), and wait
// for signals: SIGTERM/SIGINT stop cleanly, SIGHUP reloads.
//
// Exit codes: 0 clean shutdown, 1 configuration error, 2 runtime error
// (an output, the recording or a device could not be opened, e.g. for
// missing permissions).
#pragma once

#include <iosfwd>
#include <optional>
#include <string>

namespace demtrack::daemon {

inline constexpr int kExitOk = 0;
inline constexpr int kExitConfigError = 1;
inline constexpr int kExitRuntimeError = 2;

struct RunOptions {
  std::string config_file;  ///< "" = default_config_path()
  std::string log_level = "info";
  bool status_view = true;  ///< the live terminal view when stdout is a terminal
  /// Stop after this many seconds (0 = until a signal); for scripts and tests.
  double duration_s = 0;
  /// > 0: SCHED_FIFO priority of the pipeline and output threads
  /// (daemon/process/thread_priority.hpp); 0 = normal scheduling.
  int realtime_priority = 0;
};

/// $DEMTRACK_CONFIG when set, else the source tree's daemon/config/demtrackd.toml.
std::string default_config_path();

/// Runs demtrackd until a stop signal; messages on `err`.
int run_daemon(const RunOptions& options, std::ostream& err);

}  // namespace demtrack::daemon
