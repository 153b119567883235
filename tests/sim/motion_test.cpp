#include "sim/motion/motion.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "sim/motion/ground_truth.hpp"
#include "sim/motion/motion_library.hpp"

namespace demtrack::sim {
namespace {

using skel::BodyJoint;
using skel::joint;

const skel::Skeleton& skeleton() {
  static const skel::Skeleton s = skel::Skeleton::from_measurements({});
  return s;
}

double angle_between(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return a.angularDistance(b);
}

TEST(MinimumJerk, EndsAtRestAndIsMonotonic) {
  EXPECT_EQ(minimum_jerk(0.0), 0.0);
  EXPECT_EQ(minimum_jerk(1.0), 1.0);
  EXPECT_EQ(minimum_jerk(-1.0), 0.0);
  EXPECT_EQ(minimum_jerk(2.0), 1.0);
  EXPECT_DOUBLE_EQ(minimum_jerk(0.5), 0.5);
  const double h = 1e-6;
  EXPECT_NEAR((minimum_jerk(h) - minimum_jerk(0)) / h, 0.0, 1e-8);      // zero start velocity
  EXPECT_NEAR((minimum_jerk(1) - minimum_jerk(1 - h)) / h, 0.0, 1e-8);  // zero end velocity
  double prev = 0;
  for (int i = 1; i <= 100; ++i) {
    const double v = minimum_jerk(i / 100.0);
    EXPECT_GT(v, prev);
    prev = v;
  }
}

KeyframeMotion raise_right_arm(double duration) {
  BodyAngles a = neutral_pose();
  BodyAngles b = a;
  b.arms[1].elevation = a.arms[1].elevation + 1.0;
  return KeyframeMotion("raise", {{0.0, a}, {duration, b}});
}

TEST(KeyframeMotion, PassesThroughItsKeys) {
  const KeyframeMotion m = raise_right_arm(2.0);
  EXPECT_DOUBLE_EQ(m.duration(), 2.0);
  EXPECT_DOUBLE_EQ(m.angles(0.0).arms[1].elevation, neutral_pose().arms[1].elevation);
  EXPECT_DOUBLE_EQ(m.angles(2.0).arms[1].elevation, neutral_pose().arms[1].elevation + 1.0);
  EXPECT_DOUBLE_EQ(m.angles(5.0).arms[1].elevation, neutral_pose().arms[1].elevation + 1.0);
  EXPECT_DOUBLE_EQ(m.angles(1.0).arms[1].elevation, neutral_pose().arms[1].elevation + 0.5);
  // The left arm never moves.
  EXPECT_DOUBLE_EQ(m.angles(1.0).arms[0].elevation, neutral_pose().arms[0].elevation);
}

TEST(GroundTruth, AngularRateMatchesTheMinimumJerkPeak) {
  // 1 rad over T s peaks at 1.875/T rad/s halfway, about the swing axis.
  const double T = 1.6;
  const KeyframeMotion m = raise_right_arm(T);
  const TruthFrame f = truth_at(m, skeleton(), T / 2);
  const auto& upper = f.joints[joint(BodyJoint::right_upper_arm)];
  EXPECT_NEAR(upper.omega_local.norm(), 1.875 / T, 1e-6);
  const Eigen::Vector3d bone = skeleton().info(joint(BodyJoint::right_upper_arm)).bone_axis;
  const Eigen::Vector3d axis = bone.cross(Eigen::Vector3d::UnitZ()).normalized();
  EXPECT_NEAR(std::abs(upper.omega_local.normalized().dot(axis)), 1.0, 1e-9);
  // The hips and the other arm are still.
  EXPECT_NEAR(f.joints[joint(BodyJoint::hips)].omega_world.norm(), 0.0, 1e-12);
  EXPECT_NEAR(f.joints[joint(BodyJoint::left_forearm)].velocity.norm(), 0.0, 1e-12);
  // The elbow moves on a circle about the shoulder: v = ω × r.
  const Eigen::Vector3d r = dem::translation(f.joints[joint(BodyJoint::right_forearm)].world) -
                            dem::translation(upper.world);
  const Eigen::Vector3d v = upper.omega_world.cross(r);
  EXPECT_NEAR((f.joints[joint(BodyJoint::right_forearm)].velocity - v).norm(), 0.0, 1e-6);
}

TEST(Session, CrossfadesContinuously) {
  auto session = make_session(7, 12.0);
  EXPECT_GE(session->duration(), 12.0);
  const auto timeline = session->timeline();
  ASSERT_GE(timeline.size(), 3u);
  // No jumps anywhere: over 2 ms no joint turns by more than 0.04 rad
  // (20 rad/s, far above these motions' peak rates).
  const auto& s = skeleton();
  BodyPose prev = session->pose(s, 0.0);
  for (double t = 0.002; t < session->duration(); t += 0.002) {
    const BodyPose p = session->pose(s, t);
    for (std::size_t j = 0; j < skel::kJointCount; ++j) {
      ASSERT_LT(angle_between(prev.local[j], p.local[j]), 0.04) << "t=" << t << " joint " << j;
    }
    ASSERT_LT((dem::translation(prev.root) - dem::translation(p.root)).norm(), 0.02) << t;
    prev = p;
  }
}

TEST(Session, SameSeedSamePosesAndEveryKindInTheFirstRound) {
  auto a = make_session(42, 30.0);
  auto b = make_session(42, 30.0);
  auto c = make_session(43, 30.0);
  const auto& s = skeleton();
  bool differs = false;
  for (double t = 0; t < 30; t += 0.37) {
    const BodyPose pa = a->pose(s, t), pb = b->pose(s, t), pc = c->pose(s, t);
    for (std::size_t j = 0; j < skel::kJointCount; ++j) {
      ASSERT_EQ(pa.local[j].coeffs(), pb.local[j].coeffs());
      differs = differs || pa.local[j].coeffs() != pc.local[j].coeffs();
    }
  }
  EXPECT_TRUE(differs);
  const auto timeline = a->timeline();
  std::set<std::string_view> kinds;
  for (std::size_t i = 0; i < std::min<std::size_t>(kMotionKindCount, timeline.size()); ++i) {
    kinds.insert(timeline[i].second);
  }
  EXPECT_EQ(kinds.size(), std::min<std::size_t>(kMotionKindCount, timeline.size()));
}

TEST(MotionLibrary, NamesRoundTripAndMotionsStartAndEndNeutral) {
  for (std::size_t i = 0; i < kMotionKindCount; ++i) {
    const auto kind = static_cast<MotionKind>(i);
    EXPECT_EQ(motion_kind_from_string(to_string(kind)), kind);
    Rng rng(i);
    const auto m = make_motion(kind, rng);
    const BodyAngles start = m->angles(0.0);
    EXPECT_NEAR(start.arms[1].elevation, neutral_pose().arms[1].elevation, 0.03) << to_string(kind);
    // Sway aside, the end is neutral again.
    const BodyAngles end = m->angles(m->duration());
    EXPECT_NEAR(end.arms[1].elbow_flexion, neutral_pose().arms[1].elbow_flexion, 0.05)
        << to_string(kind);
    EXPECT_NEAR(end.root_position.z(), neutral_pose().root_position.z(), 1e-12) << to_string(kind);
  }
  EXPECT_FALSE(motion_kind_from_string("juggling").has_value());
}

}  // namespace
}  // namespace demtrack::sim
