// `demtrack replay FILE [--speed X] [--seek T] [--loop] [--vmc HOST:PORT]
// [--dem-port N] [--no-vmc]`: plays a recording's raw packets through the
// same pipeline as live (its recorded configuration, sim/recording/replay_source.hpp)
// into the outputs — VMC on 127.0.0.1:39539 by default, optionally the
// native DEM stream — at the recording's timing × speed (0 = as fast as
// possible), from --seek seconds after its start; a progress line on a
// terminal.
//
// Exit codes: 0 played to the end; 1 bad arguments, an unreadable
// recording or an output that cannot be opened; 2 played, but the
// recording was damaged (played up to the damage).
#pragma once

#include <cstdint>
#include <iosfwd>
#include <string>

namespace CLI {
class App;
}

namespace demtrack::daemon {

struct ReplayCommandOptions {
  std::string file;
  double speed = 1.0;
  double seek_s = 0;
  bool loop = false;
  bool vmc = true;
  std::string vmc_address = "127.0.0.1";
  std::uint16_t vmc_port = 39539;
  std::uint16_t dem_port = 0;  ///< 0: no native stream
  bool progress = false;       ///< progress line on `err` (set when it is a terminal)
  /// The live page (daemon/view/README.md) at view_address:view_port; the
  /// command line turns it on (--no-view off), callers of the function opt in.
  bool view = false;
  std::string view_address = "127.0.0.1";
  std::uint16_t view_port = 8080;
};

int run_replay_command(const ReplayCommandOptions& options, std::ostream& out, std::ostream& err);

void add_replay_command(CLI::App& app, int& exit_code);

}  // namespace demtrack::daemon
