// `demtrack export-bvh FILE OUT.bvh [--rate HZ] [--xyz] [--cm]`: the fused
// output of a recording (its /frames channel) as a BVH for Blender or
// MotionBuilder (sim/bvh/bvh_export.hpp): arm and hand hierarchy with the
// skeleton of the recording's body measurements (metadata
// "demtrack.pipeline"; defaults when absent), Y up, degrees, resampled to
// HZ (default 60). A progress bar goes to stderr when it is a terminal.
//
// Exit codes: 0 written; 1 no frames, unreadable input or the output
// cannot be written; 2 written from a damaged recording (the frames before
// and after the damage that could be read; the reader's errors reported).
#pragma once

#include <iosfwd>
#include <optional>
#include <string>

namespace CLI {
class App;
}

namespace demtrack::daemon {

struct ExportBvhOptions {
  std::string input;
  std::string output;
  double rate_hz = 60;
  bool xyz = false;  ///< XYZ rotation channels instead of ZXY
  bool cm = false;   ///< positions in centimetres instead of metres
  /// Progress bar on stderr: unset = when stderr is a terminal.
  std::optional<bool> progress;
};

int run_export_bvh(const ExportBvhOptions& options, std::ostream& out, std::ostream& err);

void add_export_bvh_command(CLI::App& app, int& exit_code);

}  // namespace demtrack::daemon
