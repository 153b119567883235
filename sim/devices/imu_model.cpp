#include "sim/devices/imu_model.hpp"

#include <cmath>
#include <utility>
#include <vector>

#include "fusion/dem.hpp"
#include "sim/motion/ground_truth.hpp"

namespace demtrack::sim {
namespace {

constexpr double kStep = 1e-3;  // s, central-difference step for the sensor's motion

Eigen::Vector3d normal3(Rng& rng, double sigma) {
  const double x = rng.normal(), y = rng.normal(), z = rng.normal();
  return Eigen::Vector3d(x, y, z) * sigma;
}

// I + scale errors on the diagonal + misalignment off it.
Eigen::Matrix3d gain_matrix(Rng& rng, double scale, double misalignment) {
  Eigen::Matrix3d m = Eigen::Matrix3d::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) m(r, c) += rng.normal() * (r == c ? scale : misalignment);
  }
  return m;
}

dem::DualQuat sensor_pose(const Motion& m, const skel::Skeleton& s, const ImuMount& mount,
                          double t) {
  const auto w = world_poses(m, s, t);
  return w[mount.segment] * dem::from_rotation_translation(mount.sensor_to_segment, mount.offset);
}

}  // namespace

ImuTruth imu_truth(const Motion& m, const skel::Skeleton& s, const ImuMount& mount,
                   const Eigen::Vector3d& earth_field, double t) {
  const dem::DualQuat before = sensor_pose(m, s, mount, t - kStep);
  const dem::DualQuat now = sensor_pose(m, s, mount, t);
  const dem::DualQuat after = sensor_pose(m, s, mount, t + kStep);
  ImuTruth truth;
  truth.orientation = now.real;
  const Eigen::Quaterniond to_sensor = now.real.conjugate();
  truth.gyro = to_sensor * angular_rate(before.real, after.real, 2 * kStep);
  const Eigen::Vector3d accel =
      (dem::translation(after) - 2 * dem::translation(now) + dem::translation(before)) /
      (kStep * kStep);
  truth.specific_force = to_sensor * (accel + Eigen::Vector3d(0, 0, kGravity));
  truth.field = to_sensor * earth_field;
  return truth;
}

ImuModel::ImuModel(ImuMount mount, ImuErrors errors, std::uint64_t seed)
    : mount_(std::move(mount)),
      errors_(std::move(errors)),
      rng_(seed),
      increment_rng_(seed ^ 0x5DE17A0ULL) {
  gyro_gain_ = gain_matrix(rng_, errors_.gyro_scale, errors_.gyro_misalignment);
  accel_gain_ = gain_matrix(rng_, errors_.accel_scale, errors_.accel_misalignment);
  soft_iron_ = gain_matrix(rng_, errors_.soft_iron, errors_.soft_iron);
  gyro_bias_ = normal3(rng_, errors_.gyro_bias);
  accel_bias_ = normal3(rng_, errors_.accel_bias);
  hard_iron_ = normal3(rng_, errors_.hard_iron);
  clock_scale_ = 1.0 + rng_.normal() * errors_.clock_drift_ppm * 1e-6;
  clock_offset_ = rng_.uniform(0.0, 100.0);
}

Eigen::Vector3d ImuModel::disturbance(double t) const {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const Disturbance& d : disturbances_) {
    const double x = (t - d.start) / d.duration;
    if (x > 0 && x < 1) {
      const double envelope = std::sin(3.14159265358979323846 * x);
      sum += d.field * envelope * envelope;  // a tool brought near and taken away
    }
  }
  return sum;
}

std::vector<ImuReading> ImuModel::advance(const Motion& m, const skel::Skeleton& s, double t1) {
  std::vector<ImuReading> out;
  const double period = 1.0 / errors_.rate_hz;
  for (;;) {
    const double nominal = static_cast<double>(counter_) * period;
    if (nominal >= t1) break;
    const double t = nominal + rng_.normal() * errors_.jitter;
    const double dt = nominal - last_t_;
    last_t_ = nominal;
    ++counter_;

    // Random walks and new disturbances advance whether or not the sample
    // reaches the host, so a dropout does not change what follows.
    gyro_bias_ += normal3(rng_, errors_.gyro_bias_walk * std::sqrt(std::max(dt, 0.0)));
    accel_bias_ += normal3(rng_, errors_.accel_bias_walk * std::sqrt(std::max(dt, 0.0)));
    // Disturbances that are over contribute nothing: forget them, so a
    // long run neither grows nor slows down.
    std::erase_if(disturbances_,
                  [&](const Disturbance& d) { return d.start + d.duration < nominal - 1.0; });
    if (rng_.uniform() < errors_.disturbance_rate * period) {
      const double duration = rng_.uniform(1.0, 4.0);
      disturbances_.push_back(
          {t, duration, normal3(rng_, errors_.disturbance_field / std::sqrt(3.0))});
    }
    const Eigen::Vector3d gyro_noise =
        normal3(rng_, errors_.gyro_noise_density * std::sqrt(errors_.rate_hz));
    const Eigen::Vector3d accel_noise =
        normal3(rng_, errors_.accel_noise_density * std::sqrt(errors_.rate_hz));
    const Eigen::Vector3d mag_noise = normal3(rng_, errors_.mag_noise);
    const Eigen::Vector3d increment_noise =
        normal3(increment_rng_, errors_.gyro_noise_density * std::sqrt(period));
    const bool dropped = rng_.uniform() < errors_.dropout;

    const ImuTruth truth = imu_truth(m, s, mount_, errors_.earth_field, t);
    const Eigen::Quaterniond before =
        previous_orientation_
            ? *previous_orientation_
            : imu_truth(m, s, mount_, errors_.earth_field, t - period).orientation;
    previous_orientation_ = truth.orientation;
    if (dropped) continue;

    ImuReading r;
    const Eigen::Vector3d turned = dem::log_rot(before.conjugate() * truth.orientation);
    r.delta_q = dem::exp_rot(gyro_gain_ * turned + gyro_bias_ * period + increment_noise);
    r.counter = counter_ - 1;
    r.t = t;
    r.device_t = clock_offset_ + t * clock_scale_;
    r.gyro = gyro_gain_ * truth.gyro + gyro_bias_ + gyro_noise;
    r.accel = accel_gain_ * truth.specific_force + accel_bias_ + accel_noise;
    const Eigen::Vector3d field = truth.field + truth.orientation.conjugate() * disturbance(t);
    r.mag = soft_iron_ * field + hard_iron_ + mag_noise;
    r.true_orientation = truth.orientation;
    out.push_back(r);
  }
  return out;
}

}  // namespace demtrack::sim
