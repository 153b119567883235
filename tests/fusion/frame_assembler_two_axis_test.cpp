// The frame assembler's two-axis heading correction, end to end on
// synthetic tracker values: IMUs on the left upper arm, forearm and hand,
// the forearm's and the hand's heading references off by known angles.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "fusion/anatomy.hpp"
#include "fusion/frame_assembler.hpp"
#include "fusion/fuser.hpp"

namespace demtrack::fusion {
namespace {

using Eigen::AngleAxisd;
using Eigen::Quaterniond;
using Eigen::Vector3d;
using skel::BodyJoint;
using skel::HandJoint;
using skel::Side;

constexpr double kDeg = 3.14159265358979323846 / 180.0;
constexpr std::size_t kUpper = 0, kFore = 1, kHand = 2;  // binding order

Quaterniond about_up(double rad) { return Quaterniond(AngleAxisd(rad, Vector3d::UnitZ())); }

FuserConfig config(bool constraints) {
  FuserConfig c;
  for (const auto segment :
       {skel::joint(BodyJoint::left_upper_arm), skel::joint(BodyJoint::left_forearm),
        skel::joint(Side::left, HandJoint::wrist)}) {
    ImuBinding b;
    b.segment = segment;
    c.imus.push_back(b);
  }
  c.joint_heading_constraints = constraints;
  // The axes are perpendicular here, as the skeleton has them. Arm poses
  // seldom turn the sensitivity's sign, so an estimated axes' offset takes
  // a share of the heading error until the poses separate the two
  // (TwoAxisHeading's own tests); these tests are about the wiring.
  c.joint_heading.axis_offset_deg = 0;
  // The skeleton's joints are exact: no violation beyond the test's
  // heading errors (the default allows for a real elbow's).
  c.joint_heading.noise_deg = 1.0;
  return c;
}

// The arm's true local rotations at t: the upper arm swings and twists,
// the elbow flexes 20–120° and pronates, the wrist flexes and deviates.
std::array<Quaterniond, skel::kJointCount> arm_at(const skel::Skeleton& s, double t) {
  anat::ArmAngles a;
  a.elevation = -0.9 + 0.6 * std::sin(0.37 * t);
  a.azimuth = 0.7 * std::sin(0.23 * t + 0.5);
  a.humeral_twist = 0.5 * std::sin(0.31 * t);
  a.elbow_flexion = 1.22 + 0.87 * std::sin(0.71 * t);
  a.forearm_twist = 0.9 * std::sin(0.29 * t + 1.0);
  a.wrist_flexion = 0.5 * std::sin(0.43 * t + 2.0);
  a.wrist_deviation = 0.25 * std::sin(0.53 * t);
  std::array<Quaterniond, skel::kJointCount> local;
  local.fill(Quaterniond::Identity());
  anat::set_arm(s, Side::left, a, local);
  return local;
}

struct Errors {
  double elbow = 0, wrist = 0;  // RMS, rad, over the frames from t0 + settle
};

// Runs [t0, t1) at 100 Hz with the forearm's heading reference off by
// fore_off and the hand's by hand_off (rad); `calibration` goes into every
// frame's inputs; scored after `settle` s.
Errors run(FrameAssembler& fa, const skel::Skeleton& s, double t0, double t1, double fore_off,
           double hand_off, std::uint64_t calibration = 0, double settle = 10) {
  const auto upper = skel::joint(BodyJoint::left_upper_arm);
  const auto fore = skel::joint(BodyJoint::left_forearm);
  const auto wrist = skel::joint(Side::left, HandJoint::wrist);
  const auto shoulder = skel::joint(BodyJoint::left_shoulder);
  FrameInputs in;
  in.imus.resize(3);
  in.calibration = calibration;
  Errors e;
  int n = 0;
  for (int k = 0; t0 + 0.01 * k < t1; ++k) {
    const double t = t0 + 0.01 * k;
    const auto local = arm_at(s, t);
    // The chain above the upper arm is held at rest (no IMU there).
    const Quaterniond w_upper = local[shoulder] * local[upper];
    const Quaterniond w_fore = w_upper * local[fore];
    const Quaterniond w_hand = w_fore * local[wrist];
    in.t_ns = std::llround(t * 1e9);
    in.imus[kUpper] = {w_upper, Vector3d::Zero(), PoseSource::exact, true};
    in.imus[kFore] = {about_up(-fore_off) * w_fore, Vector3d::Zero(), PoseSource::exact, true};
    in.imus[kHand] = {about_up(-hand_off) * w_hand, Vector3d::Zero(), PoseSource::exact, true};
    const Frame& f = fa.assemble(in);
    if (t < t0 + settle) continue;
    e.elbow += std::pow(f.joints[fore].local.real.angularDistance(local[fore]), 2);
    e.wrist += std::pow(f.joints[wrist].local.real.angularDistance(local[wrist]), 2);
    ++n;
  }
  e.elbow = std::sqrt(e.elbow / n);
  e.wrist = std::sqrt(e.wrist / n);
  return e;
}

TEST(FrameAssemblerTwoAxis, CorrectsTheForearmsAndTheHandsHeading) {
  const skel::Skeleton s = skel::Skeleton::from_measurements({});
  const FuserConfig on = config(true), off = config(false);
  FrameAssembler with(on, s), without(off, s);
  // The hand's reference agrees with the forearm's, not with the upper
  // arm's: its own correction is the forearm's plus nothing.
  const Errors a = run(with, s, 0, 60, 4 * kDeg, 4 * kDeg);
  const Errors b = run(without, s, 0, 60, 4 * kDeg, 4 * kDeg);
  std::printf("  elbow RMSE %.3f deg (without %.3f), wrist %.3f (without %.3f)\n", a.elbow / kDeg,
              b.elbow / kDeg, a.wrist / kDeg, b.wrist / kDeg);
  EXPECT_LT(a.elbow, 0.5 * kDeg);
  EXPECT_LT(a.wrist, 0.5 * kDeg);
  EXPECT_GT(b.elbow, 1 * kDeg);
  EXPECT_LT(b.wrist, 1e-6);  // hand and forearm agree: the wrist is right without
}

TEST(FrameAssemblerTwoAxis, TheHandsOwnHeadingIsCorrectedOnTopOfTheForearms) {
  const skel::Skeleton s = skel::Skeleton::from_measurements({});
  const FuserConfig on = config(true), off = config(false);
  FrameAssembler with(on, s), without(off, s);
  const Errors a = run(with, s, 0, 60, -3 * kDeg, 2 * kDeg);
  const Errors b = run(without, s, 0, 60, -3 * kDeg, 2 * kDeg);
  std::printf("  elbow RMSE %.3f deg (without %.3f), wrist %.3f (without %.3f)\n", a.elbow / kDeg,
              b.elbow / kDeg, a.wrist / kDeg, b.wrist / kDeg);
  // The wrist turns less than the elbow here and shows its heading less
  // often: 0.6° against 5° without.
  EXPECT_LT(a.elbow, 0.5 * kDeg);
  EXPECT_LT(a.wrist, 0.8 * kDeg);
  EXPECT_GT(b.wrist, 4 * kDeg);
}

// A new body calibration resets the headings: the correction learnt
// before is kept, but held less certain, so it follows the new offsets
// within seconds.
TEST(FrameAssemblerTwoAxis, ANewCalibrationIsLearntAfresh) {
  const skel::Skeleton s = skel::Skeleton::from_measurements({});
  const FuserConfig on = config(true);
  FrameAssembler kept(on, s), recalibrated(on, s);
  run(kept, s, 0, 60, 4 * kDeg, 4 * kDeg, 1);
  run(recalibrated, s, 0, 60, 4 * kDeg, 4 * kDeg, 1);
  // After the new calibration the forearm is 4° nearer its parent.
  const Errors k = run(kept, s, 60, 63, 0, 0, 1, 0);
  const Errors r = run(recalibrated, s, 60, 63, 0, 0, 2, 0);
  EXPECT_LT(r.elbow, k.elbow);
  const Errors later = run(recalibrated, s, 63, 90, 0, 0, 2, 5);
  EXPECT_LT(later.elbow, 0.5 * kDeg);
}

}  // namespace
}  // namespace demtrack::fusion
