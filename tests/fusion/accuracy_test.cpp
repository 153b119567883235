// fusion/accuracy.hpp on synthetic frame pairs: equal frames score zero, a
// constant offset scores its angle as RMSE and as offset, zero-mean noise
// scores no offset, a clavicle shrug the fuser gives the upper arm costs
// nothing, the upper arm's rate is the derivative of its scored rotation,
// non-finite pairs are counted, and still finger joints stay out of the mean.
#include "fusion/accuracy.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>

namespace demtrack::fusion {
namespace {

using skel::BodyJoint;
using skel::HandJoint;
using skel::joint;
using skel::Side;

constexpr double kDeg = 3.14159265358979323846 / 180.0;

ScoringFrame rest() {
  ScoringFrame f;
  f.rotation.fill(Eigen::Quaterniond::Identity());
  f.angular_velocity.fill(Eigen::Vector3d::Zero());
  f.hand_position = {Eigen::Vector3d(-0.8, 0, 0.4), Eigen::Vector3d(0.8, 0, 0.4)};
  return f;
}

Eigen::Quaterniond about(double angle, const Eigen::Vector3d& axis) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(angle, axis.normalized()));
}

// A moving truth: every scored joint turning at its own rate.
ScoringFrame moving(int k) {
  ScoringFrame f = rest();
  const double t = 0.01 * k;
  for (std::size_t j = 0; j < skel::kJointCount; ++j) {
    const Eigen::Vector3d axis(1.0, 0.3 * static_cast<double>(j % 5), 0.7);
    const double rate = 0.5 + 0.05 * static_cast<double>(j);
    f.rotation[j] = about(rate * t, axis);
    f.angular_velocity[j] = rate * axis.normalized();
  }
  return f;
}

// Deleted for temporaries: the reference points into the report.
const JointAccuracy& find(const AccuracyReport&&, skel::JointIndex) = delete;
const JointAccuracy& find(const AccuracyReport& r, skel::JointIndex j) {
  for (const auto* list : {&r.arm, &r.fingers}) {
    for (const JointAccuracy& a : *list) {
      if (a.joint == j) return a;
    }
  }
  throw std::runtime_error("joint not scored");
}

TEST(Accuracy, EqualFramesScoreZero) {
  AccuracyScore s;
  for (int k = 0; k < 50; ++k) s.add(moving(k), moving(k));
  const AccuracyReport r = s.report();
  EXPECT_EQ(r.frames, 50U);
  ASSERT_EQ(r.arm.size(), 6U);
  for (const auto* list : {&r.arm, &r.fingers}) {
    for (const JointAccuracy& a : *list) {
      EXPECT_LT(a.rmse, 1e-12) << skel::joint_name(a.joint);
      EXPECT_LT(a.offset, 1e-12);
      EXPECT_LT(a.velocity_rmse, 1e-12);
      EXPECT_GT(a.true_rms_speed, 0.4);
    }
  }
  EXPECT_LT(r.arm_rmse, 1e-12);
  EXPECT_LT(r.finger_rmse, 1e-12);
  EXPECT_LT(r.hand_position_rmse[0], 1e-15);
  EXPECT_EQ(r.moving_fingers, scored_finger_joints().size());
}

TEST(Accuracy, ConstantOffsetScoresItsAngleOnThatJointOnly) {
  const auto elbow = joint(BodyJoint::left_forearm);
  const Eigen::Quaterniond offset = about(7 * kDeg, Eigen::Vector3d(0.2, 1, -0.4));
  AccuracyScore s;
  for (int k = 0; k < 100; ++k) {
    const ScoringFrame truth = moving(k);
    ScoringFrame fused = truth;
    fused.rotation[elbow] = truth.rotation[elbow] * offset;
    s.add(fused, truth);
  }
  const AccuracyReport r = s.report();
  const JointAccuracy& a = find(r, elbow);
  EXPECT_NEAR(a.rmse, 7 * kDeg, 1e-9);
  EXPECT_NEAR(a.offset, 7 * kDeg, 1e-9);
  EXPECT_LT(a.velocity_rmse, 1e-12);
  for (const auto* list : {&r.arm, &r.fingers}) {
    for (const JointAccuracy& b : *list) {
      if (b.joint != elbow) {
        EXPECT_LT(b.rmse, 1e-12) << skel::joint_name(b.joint);
      }
    }
  }
  EXPECT_NEAR(r.arm_rmse, 7 * kDeg / 6, 1e-9);
}

TEST(Accuracy, ZeroMeanErrorHasNoOffset) {
  // ±5° about one axis, alternately: all error, no constant part; and the
  // sign of the quaternions the fuser hands over does not matter.
  const auto wrist = joint(Side::right, HandJoint::wrist);
  AccuracyScore s;
  for (int k = 0; k < 100; ++k) {
    const ScoringFrame truth = moving(k);
    ScoringFrame fused = truth;
    const double e = (k % 2 ? 5 : -5) * kDeg;
    fused.rotation[wrist] = truth.rotation[wrist] * about(e, Eigen::Vector3d::UnitX());
    if (k % 3 == 0) fused.rotation[wrist].coeffs() *= -1;
    s.add(fused, truth);
  }
  const AccuracyReport r = s.report();
  const JointAccuracy& a = find(r, wrist);
  EXPECT_NEAR(a.rmse, 5 * kDeg, 1e-9);
  EXPECT_LT(a.offset, 1e-9);
}

TEST(Accuracy, UpperArmIsScoredAgainstTheChest) {
  // The truth shrugs the clavicle 11°; the fuser holds it at rest and turns
  // the upper arm by as much: the arm relative to the chest is the same.
  const auto clavicle = joint(BodyJoint::right_shoulder);
  const auto upper = joint(BodyJoint::right_upper_arm);
  const Eigen::Quaterniond shrug = about(11 * kDeg, Eigen::Vector3d::UnitY());
  ScoringFrame truth = moving(3);
  truth.rotation[clavicle] = shrug;
  ScoringFrame fused = truth;
  fused.rotation[clavicle] = Eigen::Quaterniond::Identity();
  fused.rotation[upper] = shrug * truth.rotation[upper];
  EXPECT_LT(rotation_error_angle(fused, truth, upper), 1e-12);
  // The local rotation alone would have counted the shrug.
  EXPECT_NEAR(fused.rotation[upper].angularDistance(truth.rotation[upper]), 11 * kDeg, 1e-9);
}

TEST(Accuracy, UpperArmRateIsTheDerivativeOfItsScoredRotation) {
  const auto clavicle = joint(BodyJoint::left_shoulder);
  const auto upper = joint(BodyJoint::left_upper_arm);
  const Eigen::Vector3d w_clavicle(0.3, -0.2, 0.5), w_upper(-1.1, 0.4, 0.8);  // rad/s
  // Local rotations driven by constant spatial rates: q(t) = exp(ω t) q0.
  const auto at = [&](double t) {
    ScoringFrame f = rest();
    f.rotation[clavicle] = dem::exp_rot(w_clavicle * t) * about(0.2, Eigen::Vector3d::UnitZ());
    f.rotation[upper] = dem::exp_rot(w_upper * t) * about(-1.2, Eigen::Vector3d::UnitX());
    f.angular_velocity[clavicle] = w_clavicle;
    f.angular_velocity[upper] = w_upper;
    return f;
  };
  const double t = 0.4, h = 1e-6;
  const Eigen::Quaterniond before = scored_rotation(at(t - h), upper);
  const Eigen::Quaterniond after = scored_rotation(at(t + h), upper);
  const Eigen::Vector3d numeric = dem::log_rot(after * before.conjugate()) / (2 * h);
  EXPECT_LT((scored_angular_velocity(at(t), upper) - numeric).norm(), 1e-6);
}

TEST(Accuracy, NonFinitePairsAreCountedNotScored) {
  AccuracyScore s;
  ScoringFrame bad = moving(1);
  bad.angular_velocity[joint(Side::left, HandJoint::index_distal)].x() =
      std::numeric_limits<double>::quiet_NaN();
  s.add(bad, moving(1));
  s.add(moving(2), moving(2));
  ScoringFrame far = moving(3);
  far.hand_position[1].z() = std::numeric_limits<double>::infinity();
  s.add(moving(3), far);
  const AccuracyReport r = s.report();
  EXPECT_EQ(r.frames, 1U);
  EXPECT_EQ(r.non_finite, 2U);
  EXPECT_LT(r.finger_velocity_rmse, 1e-12);
}

TEST(Accuracy, StillFingerJointsStayOutOfTheMean) {
  // Only the left index MCP moves; a still tip with a fused error must not
  // count in the finger mean, the moving joint's error must.
  const auto mcp = joint(Side::left, HandJoint::index_proximal);
  const auto tip = joint(Side::left, HandJoint::index_tip);
  AccuracyScore s;
  for (int k = 0; k < 100; ++k) {
    ScoringFrame truth = rest();
    truth.rotation[mcp] = about(0.01 * k, Eigen::Vector3d::UnitX());
    truth.angular_velocity[mcp] = Eigen::Vector3d(1, 0, 0);
    ScoringFrame fused = truth;
    fused.rotation[mcp] = truth.rotation[mcp] * about(2 * kDeg, Eigen::Vector3d::UnitX());
    fused.rotation[tip] = about(30 * kDeg, Eigen::Vector3d::UnitX());
    s.add(fused, truth);
  }
  const AccuracyReport r = s.report();
  EXPECT_EQ(r.moving_fingers, 1U);
  EXPECT_NEAR(r.finger_rmse, 2 * kDeg, 1e-9);
  EXPECT_FALSE(find(r, tip).moving);
  EXPECT_NEAR(find(r, tip).rmse, 30 * kDeg, 1e-9);
}

TEST(Accuracy, HandPositionsFollowTheChain) {
  // Forward kinematics in the hips' frame: the hips' own pose does not count.
  const skel::Skeleton sk = skel::Skeleton::from_measurements({});
  std::array<Eigen::Quaterniond, skel::kJointCount> q;
  std::array<Eigen::Vector3d, skel::kJointCount> offset;
  q.fill(Eigen::Quaterniond::Identity());
  for (std::size_t j = 0; j < skel::kJointCount; ++j)
    offset[j] = sk.info(static_cast<skel::JointIndex>(j)).rest_offset;
  q[joint(BodyJoint::hips)] = about(1.0, Eigen::Vector3d::UnitZ());
  offset[joint(BodyJoint::hips)] = Eigen::Vector3d(3, 4, 5);
  const auto rest_hands = hand_positions(sk, q, offset);
  // Bend the right elbow 90° about z: the wrist swings by the forearm's length.
  const auto elbow = joint(BodyJoint::right_forearm);
  q[elbow] = about(90 * kDeg, Eigen::Vector3d::UnitZ());
  const auto bent = hand_positions(sk, q, offset);
  const double forearm = sk.info(joint(Side::right, HandJoint::wrist)).rest_offset.norm();
  EXPECT_NEAR((bent[1] - rest_hands[1]).norm(), std::sqrt(2.0) * forearm, 1e-12);
  EXPECT_LT((bent[0] - rest_hands[0]).norm(), 1e-15);
  EXPECT_GT(rest_hands[1].x(), 0.5);  // the right hand, out to +x in the T-pose
  EXPECT_NEAR(rest_hands[0].x(), -rest_hands[1].x(), 1e-12);
}

}  // namespace
}  // namespace demtrack::fusion
