// An IMU track sampled past its newest sample (a frame due before the
// tracker's next sample arrived): the rate runs on with the angular
// acceleration of the last two samples, for at most one sample interval.
#include "fusion/imu_track.hpp"

#include <gtest/gtest.h>

#include "fusion/dem.hpp"

namespace demtrack::fusion {
namespace {

constexpr std::int64_t kPeriod = 10'000'000;  // 100 Hz

// The device's own orientation (use_device_orientation), so the track's
// state is exactly what the samples say.
ImuSample sample(std::int64_t t, const Eigen::Quaterniond& q, const Eigen::Vector3d& gyro) {
  ImuSample s;
  s.device_id = "imu";
  s.host_ns = t;
  s.orientation = q;
  s.gyro = gyro;
  return s;
}

TEST(ImuTrackPrediction, TheRateRunsOnWithTheAngularAcceleration) {
  ImuTrackOptions o;
  o.use_device_orientation = true;
  ImuTrack track(o);
  const Eigen::Vector3d axis = Eigen::Vector3d(0.2, -0.5, 1).normalized();
  constexpr double kAlpha = 30;  // rad/s², about a fixed axis
  const auto rate = [&](double t) { return kAlpha * t; };
  const auto angle = [&](double t) { return 0.5 * kAlpha * t * t; };
  for (int k = 0; k <= 10; ++k) {
    const double t = k * kPeriod * 1e-9;
    track.push(
        sample(k * kPeriod, Eigen::Quaterniond(Eigen::AngleAxisd(angle(t), axis)), rate(t) * axis));
  }
  // 6 ms past the newest sample (t = 0.1 s).
  const std::int64_t at = 10 * kPeriod + 6'000'000;
  const auto q = track.at(at);
  ASSERT_TRUE(q);
  EXPECT_EQ(q->source, PoseSource::predicted);
  EXPECT_EQ(q->age_ns, 6'000'000);
  const double t = at * 1e-9;
  EXPECT_TRUE(q->state.omega.isApprox(rate(t) * axis, 1e-9)) << q->state.omega.transpose();
  const Eigen::Quaterniond truth(Eigen::AngleAxisd(angle(t), axis));
  EXPECT_LT(dem::log_rot(truth.conjugate() * q->state.orientation).norm(), 1e-9);
  // A rate held constant would be α·6 ms = 0.18 rad/s behind.
}

TEST(ImuTrackPrediction, BeyondOneIntervalTheAccelerationStopsCounting) {
  ImuTrackOptions o;
  o.use_device_orientation = true;
  ImuTrack track(o);
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  track.push(sample(0, Eigen::Quaterniond::Identity(), 1.0 * z));
  track.push(sample(kPeriod, Eigen::Quaterniond::Identity(), 2.0 * z));  // α = 100 rad/s²
  // 40 ms on (a dropout): the rate grows for one interval only.
  const auto q = track.at(kPeriod + 40'000'000);
  ASSERT_TRUE(q);
  EXPECT_TRUE(q->state.omega.isApprox(3.0 * z)) << q->state.omega.transpose();
  // A single sample, or samples too far apart, predict at the constant rate.
  ImuTrack lone(o);
  lone.push(sample(0, Eigen::Quaterniond::Identity(), 1.0 * z));
  lone.push(sample(5 * kPeriod, Eigen::Quaterniond::Identity(), 2.0 * z));
  const auto r = lone.at(5 * kPeriod + 5'000'000);
  ASSERT_TRUE(r);
  EXPECT_TRUE(r->state.omega.isApprox(2.0 * z));
}

}  // namespace
}  // namespace demtrack::fusion
