#include "daemon/cli/calibration_prompt.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ostream>

namespace demtrack::daemon {

namespace {

constexpr int kBarCells = 20;

std::string one_decimal(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f", v);
  return buf;
}

}  // namespace

std::string step_heading(const fusion::CalibrationPlan& plan, std::size_t step) {
  if (step >= plan.steps.size()) return "Calibration finished.";
  const fusion::CalibrationStep& s = plan.steps[step];
  return "Step " + std::to_string(step + 1) + "/" + std::to_string(plan.steps.size()) + ", " +
         one_decimal(s.duration_s) + " s: " + s.instruction;
}

std::string countdown_line(double duration_s, double progress) {
  const double p = std::isfinite(progress) ? std::clamp(progress, 0.0, 1.0) : 0.0;
  const double d = std::isfinite(duration_s) ? std::max(0.0, duration_s) : 0.0;
  const int filled = static_cast<int>(std::floor(p * kBarCells));
  const double left = std::max(0.0, d * (1.0 - p));
  return "  [" + std::string(static_cast<std::size_t>(filled), '#') +
         std::string(static_cast<std::size_t>(kBarCells - filled), '.') + "] hold " +
         one_decimal(left) + " s";
}

std::string lead_in_line(double seconds_left) {
  const double s = std::isfinite(seconds_left) ? std::max(0.0, seconds_left) : 0.0;
  return "Calibration starts in " + std::to_string(static_cast<int>(std::ceil(s))) +
         " s: get ready.";
}

std::string step_result_line(const std::vector<std::string>& messages) {
  if (messages.empty()) return "  ok";
  std::string line = "  problem: ";
  for (std::size_t i = 0; i < messages.size(); ++i) {
    if (i > 0) line += "; ";
    line += messages[i];
  }
  return line;
}

CalibrationPrompt::CalibrationPrompt(fusion::CalibrationPlan plan, std::ostream& out, bool terminal)
    : plan_(std::move(plan)), out_(out), terminal_(terminal), per_step_(plan_.steps.size()) {}

void CalibrationPrompt::lead_in(double seconds_left) {
  const std::string line = lead_in_line(seconds_left);
  if (terminal_) {
    out_ << "\r" << line << std::flush;
    line_open_ = true;
    return;
  }
  const int whole = static_cast<int>(std::ceil(std::max(0.0, seconds_left)));
  if (whole == last_lead_in_) return;
  last_lead_in_ = whole;
  out_ << line << "\n" << std::flush;
}

void CalibrationPrompt::begin_step(std::size_t step) {
  if (line_open_) out_ << "\n";
  line_open_ = false;
  out_ << step_heading(plan_, step) << "\n" << std::flush;
}

void CalibrationPrompt::end_step(const std::vector<std::string>& messages) {
  std::vector<std::string> mine(messages.begin() + static_cast<std::ptrdiff_t>(messages_seen_),
                                messages.end());
  messages_seen_ = messages.size();
  if (terminal_ && line_open_) {
    out_ << "\r" << countdown_line(plan_.steps[current_].duration_s, 1.0) << "\n";
  }
  line_open_ = false;
  out_ << step_result_line(mine) << "\n" << std::flush;
  per_step_[current_] = std::move(mine);
}

void CalibrationPrompt::update(std::size_t step, double progress,
                               const std::vector<std::string>& messages) {
  step = std::min(step, plan_.steps.size());
  if (!started_) {
    started_ = true;
    current_ = 0;
    if (!plan_.steps.empty()) begin_step(0);
  }
  // Every step between the one shown and the one running has ended (a
  // slow poll can skip a whole short step); its messages arrived with the
  // last transition seen, so they go to the first step that ended.
  while (current_ < step) {
    end_step(messages);
    ++current_;
    if (current_ < plan_.steps.size()) begin_step(current_);
  }
  if (current_ < plan_.steps.size() && terminal_) {
    out_ << "\r" << countdown_line(plan_.steps[current_].duration_s, progress) << std::flush;
    line_open_ = true;
  }
}

}  // namespace demtrack::daemon
