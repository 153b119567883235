#include "sim/devices/imu_model.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "sim/motion/motion_library.hpp"

namespace demtrack::sim {
namespace {

using skel::BodyJoint;
using skel::joint;

const skel::Skeleton& skeleton() {
  static const skel::Skeleton s = skel::Skeleton::from_measurements({});
  return s;
}

ImuErrors perfect() {
  ImuErrors e;
  e.gyro_noise_density = e.gyro_bias = e.gyro_bias_walk = e.gyro_scale = e.gyro_misalignment = 0;
  e.accel_noise_density = e.accel_bias = e.accel_bias_walk = e.accel_scale = e.accel_misalignment =
      0;
  e.mag_noise = e.hard_iron = e.soft_iron = 0;
  e.disturbance_rate = e.jitter = e.dropout = e.clock_drift_ppm = 0;
  return e;
}

KeyframeMotion still() {
  return KeyframeMotion("still", {{0.0, neutral_pose()}, {5.0, neutral_pose()}});
}

ImuMount forearm_mount() {
  ImuMount m;
  m.segment = joint(BodyJoint::right_forearm);
  m.sensor_to_segment =
      Eigen::Quaterniond(Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized()));
  m.offset = Eigen::Vector3d(0.15, 0.0, 0.03);
  return m;
}

TEST(ImuModel, PerfectSensorAtRestReadsGravityAndTheEarthField) {
  const KeyframeMotion m = still();
  ImuModel imu(forearm_mount(), perfect(), 1);
  const auto readings = imu.advance(m, skeleton(), 1.0);
  ASSERT_EQ(readings.size(), 100u);
  for (const ImuReading& r : readings) {
    const Eigen::Quaterniond to_sensor = r.true_orientation.conjugate();
    EXPECT_NEAR((r.accel - to_sensor * Eigen::Vector3d(0, 0, kGravity)).norm(), 0.0, 1e-6);
    EXPECT_NEAR(r.gyro.norm(), 0.0, 1e-9);
    EXPECT_NEAR((r.mag - to_sensor * perfect().earth_field).norm(), 0.0, 1e-9);
  }
  EXPECT_EQ(readings.back().counter, 99u);
}

TEST(ImuModel, PerfectSensorMeasuresTheSegmentsRotation) {
  auto session = make_session(3, 6.0);
  ImuModel imu(forearm_mount(), perfect(), 2);
  const auto readings = imu.advance(*session, skeleton(), 6.0);
  ASSERT_GT(readings.size(), 500u);
  // Integrating the gyro reproduces the true orientation change.
  Eigen::Quaterniond q = readings.front().true_orientation;
  for (std::size_t i = 1; i < readings.size(); ++i) {
    const double dt = readings[i].t - readings[i - 1].t;
    const Eigen::Vector3d w = 0.5 * (readings[i - 1].gyro + readings[i].gyro);
    q = (q * dem::exp_rot(w * dt)).normalized();
  }
  EXPECT_LT(q.angularDistance(readings.back().true_orientation), 0.01);
}

TEST(ImuModel, NoiseHasTheConfiguredDensity) {
  const KeyframeMotion m = still();
  ImuErrors e = perfect();
  e.gyro_noise_density = 1e-3;
  e.accel_noise_density = 2e-3;
  ImuModel imu(forearm_mount(), e, 3);
  const auto readings = imu.advance(m, skeleton(), 5.0);
  double gyro_var = 0, accel_var = 0;
  for (const ImuReading& r : readings) {
    gyro_var += r.gyro.squaredNorm() / 3;
    accel_var +=
        (r.accel - r.true_orientation.conjugate() * Eigen::Vector3d(0, 0, kGravity)).squaredNorm() /
        3;
  }
  const double n = static_cast<double>(readings.size());
  EXPECT_NEAR(std::sqrt(gyro_var / n), 1e-3 * std::sqrt(100.0), 0.1 * 1e-3 * std::sqrt(100.0));
  EXPECT_NEAR(std::sqrt(accel_var / n), 2e-3 * std::sqrt(100.0), 0.1 * 2e-3 * std::sqrt(100.0));
}

TEST(ImuModel, SameSeedSameBitsAndDropoutsKeepCounting) {
  auto session = make_session(5, 3.0);
  ImuErrors e;
  e.dropout = 0.05;
  ImuModel a(forearm_mount(), e, 11), b(forearm_mount(), e, 11), c(forearm_mount(), e, 12);
  const auto ra = a.advance(*session, skeleton(), 3.0);
  const auto rb = b.advance(*session, skeleton(), 3.0);
  const auto rc = c.advance(*session, skeleton(), 3.0);
  ASSERT_EQ(ra.size(), rb.size());
  for (std::size_t i = 0; i < ra.size(); ++i) {
    ASSERT_EQ(ra[i].counter, rb[i].counter);
    ASSERT_EQ(ra[i].gyro, rb[i].gyro);
    ASSERT_EQ(ra[i].accel, rb[i].accel);
    ASSERT_EQ(ra[i].mag, rb[i].mag);
  }
  EXPECT_NE(ra.front().gyro, rc.front().gyro);
  // About 5 % of 300 samples lost; the counter shows the gaps.
  EXPECT_LT(ra.size(), 300u);
  EXPECT_GT(ra.size(), 270u);
  EXPECT_GE(ra.back().counter, 290u);
  for (std::size_t i = 1; i < ra.size(); ++i) ASSERT_GT(ra[i].counter, ra[i - 1].counter);
}

TEST(ImuModel, AdvancingInPiecesEqualsAdvancingAtOnce) {
  auto session = make_session(9, 2.0);
  ImuModel whole(forearm_mount(), ImuErrors{}, 4), parts(forearm_mount(), ImuErrors{}, 4);
  const auto all = whole.advance(*session, skeleton(), 2.0);
  std::vector<ImuReading> pieces;
  for (double t = 0.25; t <= 2.0; t += 0.25) {
    const auto more = parts.advance(*session, skeleton(), t);
    pieces.insert(pieces.end(), more.begin(), more.end());
  }
  ASSERT_EQ(all.size(), pieces.size());
  for (std::size_t i = 0; i < all.size(); ++i) ASSERT_EQ(all[i].gyro, pieces[i].gyro);
}

}  // namespace
}  // namespace demtrack::sim
