// The calibration's headings brought up to date with what each 9D filter
// learnt after the pose that fixed them.
//
// A static pose fixes an IMU's heading (BodyCalibration::Imu::heading, the
// yaw of its earth frame relative to W) from the filter's orientation at
// that instant, and that orientation's heading is the filter's heading
// offset δ (its 9D frame's yaw over the gyro-locked 6D frame) at the
// time. δ is still forming then: the hard-iron fit just before the poses
// restarts its averaging, and a tool brought near the sensor during a
// pose shifts it for as long as the tool stays. Whatever δ was wrong by
// at the pose would stay in the calibration for the whole session, after
// the filter itself has put it right. The 6D frame does not move with δ,
// so the heading the pose would have given with today's δ is the old one
// plus the change of δ since: heading += δ(now) − δ(pose), averaged over
// the poses an IMU was calibrated from.
//
// What it cannot undo: the 6D frame's own drift between the pose and now
// (the vertical gyro bias left after the rest estimate, ~0.03 °/s: 0.3°
// over ten seconds), which δ follows and this reads as a change.
#pragma once

#include <vector>

#include "fusion/fuser.hpp"
#include "fusion/mounting_calibration.hpp"

namespace demtrack::fusion {

/// Adds to each calibrated 9D IMU's heading the change of its filter's
/// heading offset since the poses its calibration came from: the
/// captures' circular mean for an IMU refined by `refined` (refine_mounting's
/// result for the same captures; an IMU given the others' median heading
/// there is left alone), the last capture otherwise (the single-pose
/// calibration Fuser::calibrate made there). Returns the largest change
/// applied, rad (0 when nothing changed).
double rereference_headings(Fuser& fuser, const std::vector<StaticPoseCapture>& captures,
                            const std::vector<MultiPoseImuResult>& refined);

}  // namespace demtrack::fusion
