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

/// demtrackd --help's footer.
inline constexpr const char* kDaemonExitCodesHelp =
    "Exit codes: 0 clean shutdown (SIGTERM, SIGINT, --duration); 1 configuration error (the "
    "message names file:line:column and key); 2 runtime error (an output, the recording or a "
    "device could not be opened, or another demtrackd serves the same status socket).";

/// The installed default configuration (the package's conffile).
inline constexpr const char* kSystemConfigPath = "/etc/demtrack/demtrackd.toml";

/// What --help says the default configuration is (no machine's paths).
inline constexpr const char* kConfigOptionHelp =
    "configuration file (default: $DEMTRACK_CONFIG, else the installation's "
    "/etc/demtrack/demtrackd.toml; run from a build tree: the source tree's "
    "daemon/config/demtrackd.toml)";

/// $DEMTRACK_CONFIG when set; else, for an installed program
/// (devices/install_location.hpp), its prefix's configuration
/// (/etc/demtrack/demtrackd.toml for /usr); for a program in its build
/// tree, the source tree's daemon/config/demtrackd.toml; else
/// kSystemConfigPath.
std::string default_config_path();

/// Runs demtrackd until a stop signal; messages on `err`.
int run_daemon(const RunOptions& options, std::ostream& err);

}  // namespace demtrack::daemon
