// SegmentAcceleration against the skeleton's own forward kinematics: an
// arm whose chest turns, upper arm swings and forearm flexes on smooth
// periodic motions; the true acceleration of each sensor's point is the
// second difference of its position, the rates the difference of the
// segments' orientations. The predictor sees only the rates, at 100 Hz.
#include "fusion/segment_acceleration.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>
#include <vector>

#include "fusion/dem.hpp"

namespace demtrack::fusion {
namespace {

using Eigen::AngleAxisd;
using Eigen::Quaterniond;
using Eigen::Vector3d;

constexpr skel::JointIndex kChest = skel::joint(skel::BodyJoint::chest);
constexpr skel::JointIndex kUpperArm = skel::joint(skel::BodyJoint::left_upper_arm);
constexpr skel::JointIndex kForearm = skel::joint(skel::BodyJoint::left_forearm);
constexpr double kPeriod = 0.01;  // s, the IMUs' 100 Hz

std::int64_t ns(double t) { return std::llround(t * 1e9); }

struct Arm {
  skel::Skeleton skeleton = skel::Skeleton::from_measurements(skel::BodyMeasurements{});
  // Each sensor's mounting: segment-frame vectors → sensor frame.
  Quaterniond mount(skel::JointIndex j) const {
    return Quaterniond(AngleAxisd(0.4 + 0.3 * j, Vector3d(1, 2, 3).normalized()));
  }

  std::array<dem::DualQuat, skel::kJointCount> world(double t) const {
    std::array<Quaterniond, skel::kJointCount> local;
    local.fill(Quaterniond::Identity());
    local[kChest] = Quaterniond(AngleAxisd(0.3 * std::sin(1.1 * t), Vector3d::UnitZ()));
    local[kUpperArm] = Quaterniond(AngleAxisd(0.8 * std::sin(2.3 * t), Vector3d::UnitY())) *
                       Quaterniond(AngleAxisd(0.5 * std::cos(1.7 * t), Vector3d::UnitZ()));
    local[kForearm] = Quaterniond(AngleAxisd(1.0 + 0.9 * std::sin(4.1 * t), Vector3d::UnitZ()));
    std::array<dem::DualQuat, skel::kJointCount> w;
    skel::forward_kinematics(
        skeleton, dem::from_rotation_translation(Quaterniond::Identity(), Vector3d::Zero()), local,
        w);
    return w;
  }
  // sensor → W
  Quaterniond sensor_to_w(skel::JointIndex j, double t) const {
    return (world(t)[j].real * mount(j).conjugate()).normalized();
  }
  Vector3d sensor_position(skel::JointIndex j, double t, double fraction = 0.5) const {
    const dem::DualQuat w = world(t)[j];
    const skel::JointInfo& info = skeleton.info(j);
    return dem::translation(w) + w.real * (info.bone_axis * (fraction * info.bone_length));
  }
  // The sensor's true acceleration (gravity not included), sensor frame.
  Vector3d true_accel(skel::JointIndex j, double t) const {
    constexpr double h = 1e-4;
    const Vector3d a =
        (sensor_position(j, t + h) - 2.0 * sensor_position(j, t) + sensor_position(j, t - h)) /
        (h * h);
    return sensor_to_w(j, t).conjugate() * a;
  }
  // The sensor's angular rate, sensor frame, rad/s.
  Vector3d rate(skel::JointIndex j, double t) const {
    constexpr double h = 1e-5;
    return dem::log_rot(sensor_to_w(j, t - h).conjugate() * sensor_to_w(j, t + h)) / (2.0 * h);
  }
};

// One sample of binding i (on segment j) at t, with the sensor's
// orientation known (after the body calibration).
Vector3d sample(SegmentAcceleration& p, const Arm& arm, std::size_t i, skel::JointIndex j,
                double t) {
  return p.predict(i, ns(t), arm.rate(j, t), arm.mount(j), arm.sensor_to_w(j, t));
}

struct Worst {
  double error = 0;  // the largest |predicted − true|, m/s²
  double truth = 0;  // the largest |true|, m/s²
};

// Ten seconds of the chest, upper arm and forearm sampled at 100 Hz, the
// forearm `forearm_lag_s` after the other two; the worst over all three.
Worst run_chain(double forearm_lag_s) {
  const Arm arm;
  const std::vector<skel::JointIndex> segments = {kChest, kUpperArm, kForearm};
  SegmentAcceleration p(arm.skeleton, segments);
  Worst w;
  for (int k = 0; k < 1000; ++k) {
    for (std::size_t i = 0; i < segments.size(); ++i) {
      const double t = k * kPeriod + (segments[i] == kForearm ? forearm_lag_s : 0.0);
      const Vector3d predicted = sample(p, arm, i, segments[i], t);
      if (k < 3) continue;  // the angular acceleration needs three rates
      const Vector3d truth = arm.true_accel(segments[i], t);
      w.error = std::max(w.error, (predicted - truth).norm());
      w.truth = std::max(w.truth, truth.norm());
    }
  }
  return w;
}

TEST(SegmentAcceleration, TheChainPredictsEachSensorsAcceleration) {
  const Worst w = run_chain(0.0);
  // The forearm's point reaches about 4 m/s²; the difference of 100 Hz
  // rates leaves about a two-thousandth of that.
  EXPECT_GT(w.truth, 3.0);
  EXPECT_LT(w.error, 0.005 * w.truth) << "largest error " << w.error << " m/s²";
}

TEST(SegmentAcceleration, SensorsSampledOutOfStepStillAgree) {
  // The devices' clocks are not aligned: the forearm's samples fall 6 ms
  // after the upper arm's, so it meets a parent state 6 ms old (carried on
  // by its angular acceleration: about 1 % of the truth is left).
  const Worst w = run_chain(0.006);
  EXPECT_LT(w.error, 0.02 * w.truth) << "largest error " << w.error << " m/s²";
}

TEST(SegmentAcceleration, ASensorsOwnTurnNeedsNoOrientation) {
  // Before the body calibration there is no W: only the sensor's own turn
  // about its joint is predicted, from its rates alone.
  const Arm arm;
  const std::vector<skel::JointIndex> segments = {kUpperArm};
  SegmentAcceleration p(arm.skeleton, segments);
  double worst_error = 0;
  for (int k = 0; k < 300; ++k) {
    const double t = k * kPeriod;
    const Vector3d predicted =
        p.predict(0, ns(t), arm.rate(kUpperArm, t), arm.mount(kUpperArm), std::nullopt);
    if (k < 3) continue;
    // Own terms only: α × p + ω × (ω × p) with the true rates.
    const Vector3d w = arm.rate(kUpperArm, t);
    const Vector3d alpha = (arm.rate(kUpperArm, t + 1e-4) - arm.rate(kUpperArm, t - 1e-4)) / 2e-4;
    const skel::JointInfo& info = arm.skeleton.info(kUpperArm);
    const Vector3d lever = arm.mount(kUpperArm) * (info.bone_axis * (0.5 * info.bone_length));
    const Vector3d own = alpha.cross(lever) + w.cross(w.cross(lever));
    worst_error = std::max(worst_error, (predicted - own).norm());
  }
  EXPECT_LT(worst_error, 0.005);
}

TEST(SegmentAcceleration, AStaleOrUncalibratedParentGivesNoChain) {
  const Arm arm;
  const std::vector<skel::JointIndex> both = {kUpperArm, kForearm};
  const std::vector<skel::JointIndex> alone = {kForearm};
  SegmentAcceleration stale(arm.skeleton, both);
  SegmentAcceleration uncalibrated(arm.skeleton, both);
  SegmentAcceleration single(arm.skeleton, alone);
  for (int k = 0; k < 50; ++k) {
    const double t = k * kPeriod;
    // The upper arm's device stops after its first sample.
    if (k == 0) sample(stale, arm, 0, kUpperArm, t);
    uncalibrated.predict(0, ns(t), arm.rate(kUpperArm, t), arm.mount(kUpperArm), std::nullopt);
    const Vector3d s = sample(stale, arm, 1, kForearm, t);
    const Vector3d u = sample(uncalibrated, arm, 1, kForearm, t);
    const Vector3d expected = sample(single, arm, 0, kForearm, t);
    if (k * kPeriod * 1e9 > SegmentAcceleration::kMaxParentAgeNs) {
      EXPECT_EQ(s, expected) << "t " << t;
    }
    EXPECT_EQ(u, expected) << "t " << t;
  }
}

TEST(SegmentAcceleration, BadRatesPredictNothing) {
  const Arm arm;
  const std::vector<skel::JointIndex> segments = {kForearm};
  SegmentAcceleration p(arm.skeleton, segments);
  for (int k = 0; k < 10; ++k) sample(p, arm, 0, kForearm, k * kPeriod);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(p.predict(0, ns(0.10), Vector3d(nan, 0, 0), arm.mount(kForearm),
                      arm.sensor_to_w(kForearm, 0.10)),
            Vector3d::Zero());
  for (int k = 11; k < 20; ++k) sample(p, arm, 0, kForearm, k * kPeriod);
  // A rate spike of 2000 °/s within one sample: its difference is no limb's.
  const Vector3d spike = p.predict(0, ns(0.20), arm.rate(kForearm, 0.2) + Vector3d(35, 0, 0),
                                   arm.mount(kForearm), arm.sensor_to_w(kForearm, 0.2));
  EXPECT_EQ(spike, Vector3d::Zero());
  // Back to plausible rates: plausible predictions again, and finite.
  for (int k = 21; k < 30; ++k) {
    const Vector3d a = sample(p, arm, 0, kForearm, k * kPeriod);
    EXPECT_TRUE(a.allFinite());
    EXPECT_LT(a.norm(), SegmentAcceleration::kMaxPrediction);
  }
}

}  // namespace
}  // namespace demtrack::fusion
