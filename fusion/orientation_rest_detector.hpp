// Rest detection for one IMU: the sensor is at rest when gyroscope and
// accelerometer have stayed close to their own low-pass filtered values for a
// minimum time, and the filtered rate is small enough to be a bias. A slow,
// steady rotation (a few tenths of °/s) meets all of that and would be
// taken for bias; it shows as the filtered gravity direction turning in the
// sensor frame, which a resting sensor's does not.
#pragma once

#include <Eigen/Core>

#include "fusion/orientation_filter_params.hpp"
#include "fusion/orientation_lowpass.hpp"

namespace demtrack::fusion {

class OrientationRestDetector {
 public:
  OrientationRestDetector() = default;
  /// ts_s: nominal sampling period, s.
  OrientationRestDetector(const OrientationFilterParams& p, double ts_s);

  /// gyro in rad/s, acc in m/s² (sensor frame), dt_s the time since the last
  /// update. Returns at_rest().
  bool update(const Eigen::Vector3d& gyro, const Eigen::Vector3d& acc, double dt_s);

  /// Restarts the rest timer (after a time gap, for instance).
  void restart_timer() {
    rest_time_s_ = 0.0;
    anchor_age_s_ = -1.0;
    at_rest_ = false;
  }

  bool at_rest() const { return at_rest_; }
  /// Low-pass filtered gyroscope, rad/s: the bias measurement during rest.
  const Eigen::Vector3d& gyro_lowpass() const { return gyro_lp_.value(); }

 private:
  Lowpass<3> gyro_lp_, acc_lp_;
  double min_time_s_ = 1.5;
  double th_gyro2_ = 0.0;    // (rad/s)²
  double th_acc2_ = 0.0;     // (m/s²)²
  double bias_clip_ = 0.0;   // rad/s
  double tilt_floor_ = 0.0;  // rad
  double tilt_rate_ = 0.0;   // rad/s
  double tilt_window_s_ = 2.0;
  Eigen::Vector3d acc_ref_ = Eigen::Vector3d::Zero();  // unit, the filtered gravity at the anchor
  double anchor_age_s_ = -1.0;                         // time since the anchor (< 0: none)
  double rest_time_s_ = 0.0;
  bool at_rest_ = false;
};

}  // namespace demtrack::fusion
