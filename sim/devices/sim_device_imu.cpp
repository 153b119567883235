#include "sim/devices/sim_device_imu.hpp"

#include <algorithm>
#include <cmath>

namespace demtrack::sim {

DeviceOrientation::DeviceOrientation(std::uint64_t seed, double heading_error, double noise)
    : rng_(seed), heading_(0), noise_(noise) {
  heading_ = rng_.uniform(-heading_error, heading_error);
}

Eigen::Quaterniond DeviceOrientation::report(const Eigen::Quaterniond& q_true) {
  const Eigen::Vector3d n(rng_.normal(0.0, noise_), rng_.normal(0.0, noise_),
                          rng_.normal(0.0, noise_));
  const Eigen::Quaterniond heading(Eigen::AngleAxisd(heading_, Eigen::Vector3d::UnitZ()));
  const double angle = n.norm();
  const Eigen::Quaterniond jitter = angle > 0
                                        ? Eigen::Quaterniond(Eigen::AngleAxisd(angle, n / angle))
                                        : Eigen::Quaterniond::Identity();
  Eigen::Quaterniond q = (jitter * heading * q_true).normalized();
  // One hemisphere (w ≥ 0), as devices send it.
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  return q;
}

ImuSample reading_to_sample(const ImuReading& r, const PowerUp& power_up,
                            const Eigen::Quaterniond* orientation) {
  ImuSample s;
  s.counter = r.counter - power_up.counter;
  s.device_ns = std::max<std::int64_t>(
      0, static_cast<std::int64_t>(std::llround((r.device_t - power_up.device_t) * 1e9)));
  s.gyro = r.gyro;
  s.accel = r.accel;
  s.delta_q = r.delta_q;
  s.mag = r.mag;
  s.mag_unit = MagUnit::microtesla;
  if (orientation != nullptr) s.orientation = *orientation;
  s.frame = EarthFrame::enu;
  return s;
}

}  // namespace demtrack::sim
