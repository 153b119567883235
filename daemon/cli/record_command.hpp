// `demtrack record [-c FILE] -o OUT.mcap [--duration S]`: runs the station
// of a demtrackd configuration (simulated by default, live when the file
// says so) in real time and records the session to OUT — raw packets,
// decoded samples, frames, /tf, /events, the configuration, profiles and
// calibration as attachments, and for a simulated trainee its ground
// truth — while feeding the configured outputs, as demtrackd would.
// Stops after --duration seconds or at SIGINT/SIGTERM, closes the file
// cleanly (summary, index) and prints one summary line.
//
// Exit codes (daemon/cli/run_command.hpp): 0 recorded; 1 bad arguments or a
// configuration error; 2 runtime error (OUT cannot be created, an output
// or device cannot be opened, the recording failed while running).
#pragma once

#include <cstdint>
#include <iosfwd>
#include <optional>
#include <string>

#include "daemon/config/daemon_config.hpp"

namespace CLI {
class App;
}

namespace demtrack::daemon {

struct RecordCommandOptions {
  std::string config_file;  ///< "" = default_config_path()
  std::string output;       ///< the .mcap file to write
  double duration_s = 0;    ///< stop after this many seconds; 0 = until SIGINT/SIGTERM
  std::string log_level = "warn";
  /// Progress: 0 none, 1 a redrawn line on `err` (a terminal), 2 one
  /// plain line per second on `out` ("recorded S s, N messages, B bytes").
  int progress = 0;
  bool plain_progress = false;  ///< --progress: mode 2 when `err` is not a terminal
};

/// Loads `path` ("" = default_config_path()) for a command named `command`:
/// the configuration with `file` set, or nullopt after writing every
/// error (file:line:col key: message) and a count to `err`.
std::optional<DaemonConfig> load_command_config(const std::string& path, const std::string& command,
                                                std::ostream& err);

/// Runs the recording; the summary line goes to `out`, problems to `err`.
/// Blocks SIGINT/SIGTERM/SIGHUP in the calling thread while it runs (they
/// are read from a signalfd, daemon/process/signals.hpp).
int run_record_command(const RecordCommandOptions& options, std::ostream& out, std::ostream& err);

void add_record_command(CLI::App& app, int& exit_code);

}  // namespace demtrack::daemon
