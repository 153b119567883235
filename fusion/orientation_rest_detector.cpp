#include "fusion/orientation_rest_detector.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace demtrack::fusion {

namespace {
constexpr double kDeg = std::numbers::pi / 180.0;
}

OrientationRestDetector::OrientationRestDetector(const OrientationFilterParams& p, double ts_s)
    : gyro_lp_(butterworth_lowpass(p.rest_filter_tau_s, ts_s), p.rest_filter_tau_s, ts_s),
      acc_lp_(butterworth_lowpass(p.rest_filter_tau_s, ts_s), p.rest_filter_tau_s, ts_s),
      min_time_s_(p.rest_min_time_s),
      th_gyro2_((p.rest_threshold_gyro_dps * kDeg) * (p.rest_threshold_gyro_dps * kDeg)),
      th_acc2_(p.rest_threshold_acc_m_s2 * p.rest_threshold_acc_m_s2),
      bias_clip_(p.bias_clip_dps * kDeg),
      tilt_floor_(p.rest_tilt_floor_deg * kDeg),
      tilt_rate_(p.rest_tilt_rate_dps * kDeg),
      tilt_window_s_(p.rest_tilt_window_s) {}

bool OrientationRestDetector::update(const Eigen::Vector3d& gyro, const Eigen::Vector3d& acc,
                                     double dt_s) {
  const Eigen::Vector3d& g_lp = gyro_lp_.step(gyro);
  const Eigen::Vector3d& a_lp = acc_lp_.step(acc);
  // A large constant rate is rotation, not bias: the filtered rate must also
  // be within the bias range on every axis.
  bool still = (gyro - g_lp).squaredNorm() < th_gyro2_ && (acc - a_lp).squaredNorm() < th_acc2_ &&
               g_lp.cwiseAbs().maxCoeff() < bias_clip_;
  const double a_norm = a_lp.norm();
  if (still && tilt_rate_ + tilt_floor_ > 0.0 && a_norm > 0.0) {
    const Eigen::Vector3d dir = a_lp / a_norm;
    if (anchor_age_s_ < 0.0 || anchor_age_s_ >= tilt_window_s_) {
      acc_ref_ = dir;
      anchor_age_s_ = 0.0;
    } else {
      anchor_age_s_ += dt_s;
      // sin of the angle the filtered gravity turned since the anchor.
      const double turned = acc_ref_.cross(dir).norm();
      if (turned > std::sin(std::min(tilt_floor_ + tilt_rate_ * anchor_age_s_, 1.0))) {
        still = false;
      }
    }
  }
  if (still) {
    rest_time_s_ += dt_s;
  } else {
    rest_time_s_ = 0.0;
    anchor_age_s_ = -1.0;
  }
  at_rest_ = rest_time_s_ >= min_time_s_;
  return at_rest_;
}

}  // namespace demtrack::fusion
