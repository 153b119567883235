// `demtrack calibrate [-c FILE] [--plan NAME] [--functional] [--output CAL.toml]
//  [--socket PATH] [--standalone]`: the guided calibration.
//
// Beside a running demtrackd (its status socket answers: --socket, the
// configuration's [status] socket, or where `demtrack status` looks) the
// plan runs on the daemon's station over its control socket, which keeps
// streaming (remote_calibration.hpp); the daemon refuses while another
// calibration runs. Otherwise (or --standalone) it runs the station of the configuration (no
// outputs, no recording), and for each step of the plan (--plan: full,
// the default: stand still and magnetometer rotations, which also remove
// each 9D IMU's gyro bias and hard iron, then two-pose's steps; two-pose, a
// T-pose, which fixes every arm IMU's mounting about the vertical, then
// standard's; standard, N-pose and hand poses; with --functional also
// the elbow-flexion step: fusion::CalibrationPlan) tells the person what
// to do and for how long, with a countdown on a terminal
// (daemon/cli/calibration_prompt.hpp), while the station's pipeline runs the
// plan (Pipeline::start_calibration). Each step's result is reported
// (the procedure's messages name a device that had no data). When every
// step succeeded, the user's calibration file (config.user.calibration_file,
// or --output) is written atomically (devices/pipeline/calibration_file.hpp).
//
// Simulated source: the trainee performs the plan from the station's
// start (sim/motion/calibration_motion.hpp, the path of the daemon's automatic
// calibration), so the command completes unattended. Live source: a
// lead-in countdown, then the plan starts at the pipeline's clock.
//
// Exit codes: 0 written; 1 bad arguments or configuration error (also: no
// output file named); 2 runtime error (a step failed, interrupted, the
// station or the file could not be written) — then no file is written.
#pragma once

#include <cstdint>
#include <functional>
#include <iosfwd>
#include <string>

namespace CLI {
class App;
}

namespace demtrack::daemon {

class Station;

struct CalibrateCommandOptions {
  std::string config_file;    ///< "" = default_config_path()
  std::string output;         ///< "" = the configuration's user.calibration_file
  std::string plan = "full";  ///< fusion::CalibrationPlan::base_names()
  bool functional = false;    ///< add the elbow-flexion step
  std::string log_level = "warn";
  bool terminal = false;  ///< countdown redrawn in place (set when stdout is a terminal)
  /// Live source: seconds of "get ready" before the first step.
  double lead_in_s = 3.0;
  /// A running demtrackd's status socket ("" = the configuration's, then
  /// where `demtrack status` looks); with one running the plan runs there.
  std::string socket;
  /// Open the devices here even when a demtrackd runs.
  bool standalone = false;
  /// Tests: run on the station's virtual clock (as fast as the CPU allows;
  /// always standalone).
  bool virtual_clock = false;
  /// Tests: called after the station is built, before it starts (fault
  /// injection, e.g. unplugging a simulated device).
  std::function<void(Station&)> prepare;
};

/// Runs the guided calibration; the guide goes to `out`, problems to `err`.
int run_calibrate_command(const CalibrateCommandOptions& options, std::ostream& out,
                          std::ostream& err);

void add_calibrate_command(CLI::App& app, int& exit_code);

}  // namespace demtrack::daemon
