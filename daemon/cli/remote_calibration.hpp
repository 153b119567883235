// `demtrack calibrate` beside a running demtrackd: the plan runs on the
// daemon's station (its devices, its pipeline; the outputs keep
// streaming) instead of the command opening the devices itself. The
// command asks over the control socket (daemon/status/control_server.hpp)
// for the plan, follows its steps in the status JSON and shows them as
// the standalone guide does (calibration_prompt.hpp), and when the plan is
// done asks for the result and writes the calibration file.
#pragma once

#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include "fusion/calibration_procedure.hpp"

namespace demtrack::daemon {

class SignalWatcher;

/// The status socket of a running demtrackd: `configured` when it is set
/// and served, else the first served of the places `demtrack status`
/// looks at (the user's, the system service's, the fallback); nullopt
/// when no daemon answers.
std::optional<std::string> running_daemon_status_socket(const std::string& configured);

struct RemoteCalibration {
  std::string status_socket;  ///< of the running daemon
  std::string plan_name;      ///< as fusion::CalibrationPlan::named takes it
  fusion::CalibrationPlan plan;
  std::string output;  ///< the calibration file to write
  bool terminal = false;
};

/// Runs it; exit codes as run_calibrate_command's (0 written, 2 refused,
/// failed, interrupted or not written).
int run_remote_calibration(const RemoteCalibration& r, SignalWatcher& signals, std::ostream& out,
                           std::ostream& err);

}  // namespace demtrack::daemon
