// What `demtrack calibrate` tells the person being calibrated: for each
// step of the plan a heading (number, what to do, for how long), while it
// runs a countdown, and when it ends whether it worked. Pure text
// rendering on a std::ostream, so it is tested without a terminal.
//
// On a terminal the countdown is one line redrawn in place ("\r"); on
// anything else (a log, a pipe) only whole lines are written: the heading
// when a step starts and its result when it ends.
#pragma once

#include <cstddef>
#include <iosfwd>
#include <string>
#include <vector>

#include "fusion/calibration_procedure.hpp"

namespace demtrack::daemon {

/// "Step 2/5, 1.2 s: Open both hands flat with the fingers straight and together."
std::string step_heading(const fusion::CalibrationPlan& plan, std::size_t step);

/// The countdown of a step `progress` (0..1, clamped) through a step of
/// `duration_s`: "  [##########..........] hold 1.2 s" (a 20-cell bar and
/// the seconds left, one decimal, never negative).
std::string countdown_line(double duration_s, double progress);

/// The lead-in before the plan starts: "Calibration starts in 3 s: get ready."
std::string lead_in_line(double seconds_left);

/// A finished step: "  ok" or "  problem: <m1>; <m2>" for the messages
/// the procedure added while it ran.
std::string step_result_line(const std::vector<std::string>& messages);

/// Drives the rendering from the procedure's state, polled at any rate:
/// it notices step changes itself and writes each heading and result once.
class CalibrationPrompt {
 public:
  CalibrationPrompt(fusion::CalibrationPlan plan, std::ostream& out, bool terminal);

  /// Lead-in countdown (terminal: redrawn; plain: one line per whole second).
  void lead_in(double seconds_left);
  /// The procedure is in `step` (plan().steps.size() = finished) with
  /// `progress` through it; `messages` are all of the procedure's
  /// messages so far (attributed to the step that was running when they
  /// appeared).
  void update(std::size_t step, double progress, const std::vector<std::string>& messages);
  /// Per step of the plan, the messages it ended with (empty: ok, or not
  /// ended yet), for the summary.
  const std::vector<std::vector<std::string>>& step_messages() const { return per_step_; }

 private:
  void begin_step(std::size_t step);
  void end_step(const std::vector<std::string>& messages);

  fusion::CalibrationPlan plan_;
  std::ostream& out_;
  bool terminal_;
  std::size_t current_ = 0;
  bool started_ = false;
  bool line_open_ = false;  // a countdown line waits for its newline
  std::size_t messages_seen_ = 0;
  int last_lead_in_ = -1;
  std::vector<std::vector<std::string>> per_step_;
};

}  // namespace demtrack::daemon
