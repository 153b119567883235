// fit_arm_to_joints: an actor's arm onto our elbow (hinge + pronation) and
// wrist (flexion + deviation), keeping where the limbs point.
#include "sim/bvh/arm_retarget.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "fusion/anatomy.hpp"
#include "fusion/dem.hpp"

namespace demtrack::sim {
namespace {

using Eigen::Quaterniond;
using Eigen::Vector3d;
using BJ = skel::BodyJoint;
using skel::Side;

constexpr double kDeg = std::numbers::pi / 180.0;

const skel::Skeleton& skeleton() {
  static const skel::Skeleton s = skel::Skeleton::from_measurements({});
  return s;
}

struct Axes {
  Vector3d bone, elbow_flexion, wrist_flexion, wrist_deviation;
};

// The axes as anat::set_arm turns them (the fuser's two-axis joints).
Axes axes(Side side) {
  const Vector3d b =
      skeleton()
          .info(skel::joint(side == Side::left ? BJ::left_forearm : BJ::right_forearm))
          .bone_axis;
  return {b, b.cross(Vector3d::UnitY()).normalized(), b.cross(-Vector3d::UnitZ()).normalized(),
          b.cross(Vector3d::UnitY()).normalized()};
}

Quaterniond random_rotation(std::mt19937& rng, double max_angle) {
  std::normal_distribution<double> n;
  std::uniform_real_distribution<double> u(0.0, max_angle);
  const Vector3d axis = Vector3d(n(rng), n(rng), n(rng)).normalized();
  return Quaterniond(Eigen::AngleAxisd(u(rng), axis));
}

struct Arm {
  Quaterniond upper, fore, wrist;
};

TEST(ArmRetarget, KeepsWhereTheLimbsPointAndMakesTheWristOurs) {
  std::mt19937 rng(7);
  for (const Side side : {Side::left, Side::right}) {
    const Axes x = axes(side);
    for (int i = 0; i < 400; ++i) {
      // Wrists within 60° (beyond it the twist move fades, arm_retarget.hpp).
      const Arm in{random_rotation(rng, 2.0), random_rotation(rng, 2.0), random_rotation(rng, 1.0)};
      Arm out = in;
      fit_arm_to_joints(skeleton(), side, 0.4, &out.upper, out.fore, &out.wrist);
      // The hand's rotation relative to the shoulder is the actor's.
      EXPECT_LT((in.upper * in.fore * in.wrist).angularDistance(out.upper * out.fore * out.wrist),
                1e-9);
      // The upper arm still points where it did.
      EXPECT_LT(((in.upper * x.bone) - (out.upper * x.bone)).norm(), 1e-9);
      // The forearm points where it did, and the wrist is flexion then
      // deviation (its second axis stays perpendicular to the first).
      EXPECT_LT(((in.upper * in.fore * x.bone) - (out.upper * out.fore * x.bone)).norm(), 1e-9);
      EXPECT_NEAR(x.wrist_flexion.dot(out.wrist * x.wrist_deviation), 0.0, 1e-9);
    }
  }
}

// An elbow whose hinge is tilted against ours (CMU's, by up to 30°): the
// clip's turn is the tilt, the upper arm takes it as a turn about its
// bone, and the elbow is then exactly our flexion and pronation.
TEST(ArmRetarget, ATiltedHingeBecomesHumeralRotationAndOurElbow) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> tilt(-40 * kDeg, 40 * kDeg);
  std::uniform_real_distribution<double> flexion(0.0, 140 * kDeg);
  std::uniform_real_distribution<double> pronation(-1.5, 1.5);
  for (const Side side : {Side::left, Side::right}) {
    const Axes x = axes(side);
    for (int clip = 0; clip < 20; ++clip) {
      const double psi = tilt(rng);
      std::vector<Quaterniond> fore;
      fore.reserve(50);
      for (int k = 0; k < 50; ++k) {
        fore.push_back(Quaterniond(Eigen::AngleAxisd(psi, x.bone)) *
                       Quaterniond(Eigen::AngleAxisd(flexion(rng), x.elbow_flexion)) *
                       Quaterniond(Eigen::AngleAxisd(pronation(rng), x.bone)));
      }
      const double turn = elbow_hinge_turn(skeleton(), side, fore);
      EXPECT_NEAR(turn, psi, 1e-9);
      for (const Quaterniond& f : fore) {
        const Quaterniond upper = random_rotation(rng, 2.0);
        Arm out{upper, f, Quaterniond::Identity()};
        fit_arm_to_joints(skeleton(), side, turn, &out.upper, out.fore, nullptr);
        EXPECT_NEAR(x.elbow_flexion.dot(out.fore * x.bone), 0.0, 1e-9);
        EXPECT_LT(out.upper.angularDistance(upper * Quaterniond(Eigen::AngleAxisd(psi, x.bone))),
                  1e-9);
      }
    }
  }
}

// Straight elbows say nothing about the hinge; a clip of only those turns
// nothing.
TEST(ArmRetarget, StraightElbowsDoNotCount) {
  const Axes x = axes(Side::left);
  const Vector3d sideways = x.bone.cross(x.elbow_flexion).normalized();
  std::vector<Quaterniond> fore;
  fore.reserve(31);
  for (int k = 0; k < 30; ++k) {
    fore.push_back(Quaterniond(Eigen::AngleAxisd(0.3 * k * kDeg, sideways)));
  }
  EXPECT_EQ(elbow_hinge_turn(skeleton(), Side::left, fore), 0.0);
  fore.push_back(Quaterniond(Eigen::AngleAxisd(60 * kDeg, sideways)));
  EXPECT_NEAR(std::abs(elbow_hinge_turn(skeleton(), Side::left, fore)), 90 * kDeg, 1e-9);
}

TEST(ArmRetarget, OurOwnArmIsLeftAsItIs) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (const Side side : {Side::left, Side::right}) {
    for (int i = 0; i < 100; ++i) {
      anat::ArmAngles a;
      a.elevation = u(rng);
      a.azimuth = u(rng);
      a.humeral_twist = u(rng);
      a.elbow_flexion = 1.2 * (u(rng) + 1.0);
      a.forearm_twist = 1.5 * u(rng);
      a.wrist_flexion = u(rng);
      a.wrist_deviation = 0.4 * u(rng);
      std::array<Quaterniond, skel::kJointCount> local;
      local.fill(Quaterniond::Identity());
      anat::set_arm(skeleton(), side, a, local);
      const bool left = side == Side::left;
      const auto upper = skel::joint(left ? BJ::left_upper_arm : BJ::right_upper_arm);
      const auto fore = skel::joint(left ? BJ::left_forearm : BJ::right_forearm);
      const auto wrist = skel::joint(side, skel::HandJoint::wrist);
      Arm out{local[upper], local[fore], local[wrist]};
      EXPECT_NEAR(elbow_hinge_turn(skeleton(), side, {local[fore]}), 0.0, 1e-9);
      fit_arm_to_joints(skeleton(), side, 0.0, &out.upper, out.fore, &out.wrist);
      EXPECT_LT(out.upper.angularDistance(local[upper]), 1e-9);
      EXPECT_LT(out.fore.angularDistance(local[fore]), 1e-9);
      EXPECT_LT(out.wrist.angularDistance(local[wrist]), 1e-9);
    }
  }
}

}  // namespace
}  // namespace demtrack::sim
