// `demtrack accuracy REC.mcap [--json] [--from S]`: a recording's fused
// /frames scored against its /ground_truth (both demtrack.frame.v1,
// sim/recording/recording.hpp) with fusion/accuracy.hpp's definitions: per
// arm joint (the upper arm against the chest, the elbow, the wrist) and per
// finger joint the orientation RMSE (deg), its constant part (the angle of
// the mean error rotation, deg), the angular-velocity RMSE (deg/s) beside
// the true RMS angular speed (deg/s); the wrists' position RMSE (mm, in the
// hips' frame); the means over the six arm joints and over the finger
// joints that move (true RMS speed above fusion::kMovingSpeed, 1°/s).
//
// Scored span: from the end of the last calibration the recording holds
// (its /events "calibration" "start <plan>" time plus the plan's duration),
// from the recording's start without one, or from `--from S` (seconds after
// the recording's first message), to the last frame.
//
// Pairing: each /frames message with the /ground_truth one of equal t_ns
// (what `demtrack sim` writes); without one, the nearest within
// kMaxPairGapNs, which the output says. A pair where either side has a
// non-finite number, lacks a skeleton joint or does not decode is counted
// and reported, not scored.
//
// Output: a table (default) or one JSON object (--json): arm_rmse_deg,
// finger_rmse_deg, arm_velocity_rmse_dps, finger_velocity_rmse_dps,
// hand_position_rmse_mm {left_wrist, right_wrist}, joints {name →
// {rmse_deg, offset_deg, velocity_rmse_dps, true_rms_speed_dps, moving}},
// and the span and pairing counts; null for a number that cannot be given.
//
// Exit codes: 0 scored; 1 the file cannot be read (missing, not MCAP,
// truncated or damaged: the reader's first error is named); 2 nothing to
// score: no /ground_truth (or no /frames), or no pair in the scored span.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <optional>
#include <string>

namespace CLI {
class App;
}

namespace demtrack::daemon {

/// A /frames message without a /ground_truth of equal t_ns pairs with the
/// nearest one at most this far away (ns): two frames at the default
/// 100 Hz; further, the motion in between would be scored as error.
inline constexpr std::int64_t kMaxPairGapNs = 20'000'000;

struct AccuracyOptions {
  std::string input;
  bool json = false;
  std::optional<double> from_s;  ///< s after the recording's first message; overrides calibration
};

/// Prints the report to `out`, diagnostics to `err`; returns the exit code.
int run_accuracy(const AccuracyOptions& options, std::ostream& out, std::ostream& err);

/// Registers `accuracy` on the `demtrack` app; its exit code goes to `exit_code`.
void add_accuracy_command(CLI::App& app, int& exit_code);

}  // namespace demtrack::daemon
