// The one rule for starting a calibration on a running station, shared by
// every control path (the live page's buttons, `demtrack calibrate`
// against demtrackd): one at a time. A start while a plan runs is refused
// with a reason naming the step it is in; the page answers 409 then, the
// control socket "refused".
#pragma once

#include <chrono>
#include <mutex>
#include <string>

#include "fusion/calibration_procedure.hpp"

namespace demtrack::daemon {

class Station;

class CalibrationGate {
 public:
  explicit CalibrationGate(Station& station) : station_(station) {}

  /// Starts `plan` at the station's next pipeline pass; "" when started,
  /// else why not ("<what> refused: a calibration is running (step 2 of
  /// 5); wait for it to finish").
  std::string start(const fusion::CalibrationPlan& plan, const std::string& what);

 private:
  Station& station_;
  std::mutex mutex_;
  std::chrono::steady_clock::time_point last_start_{};
};

}  // namespace demtrack::daemon
