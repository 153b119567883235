// What the status says about a pipeline's calibration plan: the running
// step (its instruction, number, progress, pose and countdown), the
// procedure's messages and, once the plan has ended, each IMU's result
// with its quality figure. One function for every status that shows it:
// demtrackd's station and `demtrack replay`'s page.
#pragma once

#include <cstdint>
#include <string>

#include "daemon/status/station_status.hpp"
#include "devices/pipeline/pipeline.hpp"
#include "fusion/calibration_procedure.hpp"

namespace demtrack::daemon {

/// CalibrationStatusView::pose: the step's pose by name ("n_pose",
/// "hand_fist", ...), for the page's picture of it.
std::string calibration_pose_name(const fusion::CalibrationStep& step);

/// The view of `pipeline`'s calibration at `now_ns` (the pipeline's
/// clock); state "none" when it never ran a plan.
CalibrationStatusView calibration_status(const Pipeline& pipeline, std::int64_t now_ns);

}  // namespace demtrack::daemon
