#include "daemon/station/calibration_gate.hpp"

#include "daemon/station/station.hpp"

namespace demtrack::daemon {

namespace {
// The station's status says "running" only from its next snapshot
// (≤ 100 ms after the plan starts at the pipeline's next pass), so a start
// within the last second counts as running too.
constexpr std::chrono::seconds kJustStarted{1};
}  // namespace

std::string CalibrationGate::start(const fusion::CalibrationPlan& plan, const std::string& what) {
  std::lock_guard lock(mutex_);
  const StationStatus s = station_.status();
  const auto now = std::chrono::steady_clock::now();
  if (s.calibration.state == "running" || now - last_start_ < kJustStarted) {
    return what + " refused: a calibration is running (step " +
           std::to_string(s.calibration.step_number) + " of " +
           std::to_string(s.calibration.steps) + "); wait for it to finish";
  }
  station_.start_calibration(plan);
  last_start_ = now;
  return "";
}

}  // namespace demtrack::daemon
