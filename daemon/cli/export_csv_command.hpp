// `demtrack export-csv FILE OUT.csv [--joints a,b,...]`: a recording's
// fused frames (/frames) as CSV for spreadsheets and pandas, one row per
// frame, and — when the recording has /ground_truth (`demtrack sim`,
// `demtrack record` of a simulated station) — the truth of the same
// instant beside each joint's values.
//
// Columns: `t_s` (seconds since the first frame), `t_ns` (the frame's
// CLOCK_MONOTONIC time), then per joint, in the recording's joint order
// (or the order --joints gives):
//   <joint>.rx_deg, .ry_deg, .rz_deg  the joint's rotation in its parent
//                                     as a rotation vector (axis × angle), degrees
//   <joint>.angle_deg                 its length: the rotation angle, degrees
//   <joint>.wx_dps, .wy_dps, .wz_dps  angular velocity relative to the parent,
//                                     in the parent frame, degrees per second
//   <joint>.flags                     the frame's flags by name, '|'-separated:
//                                     valid, tracked, angular_velocity,
//                                     linear_velocity, limit, then the pose
//                                     source (exact, interpolated, predicted,
//                                     held, decaying, invalid, fixed)
//   with truth: <joint>.true_rx_deg ... .true_angle_deg, .true_wx_dps ...
//   (empty cells for a frame without a truth of its time).
// Numbers with 6 decimals, '.' as the decimal point, RFC 4180 lines (\r\n).
//
// Exit codes: 0 written; 1 bad arguments (an unknown joint: the message
// lists the recording's), no frames, unreadable input or unwritable
// output; 2 written from a damaged recording; 130 interrupted (Ctrl-C or
// SIGTERM; the rows so far are written and the summary says so).
#pragma once

#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

namespace CLI {
class App;
}

namespace demtrack::daemon {

struct ExportCsvOptions {
  std::string input;
  std::string output;
  std::vector<std::string> joints;  ///< empty = every joint
  /// Progress bar on stderr: unset = when stderr is a terminal.
  std::optional<bool> progress;
};

/// The flags column's text for packed frame flags (recording_sink.hpp's pack_flags).
std::string flag_names(std::uint32_t flags);

int run_export_csv(const ExportCsvOptions& options, std::ostream& out, std::ostream& err);

void add_export_csv_command(CLI::App& app, int& exit_code);

}  // namespace demtrack::daemon
