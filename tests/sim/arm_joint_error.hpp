// How the simulator accuracy tests score an arm joint against the
// ground truth: the shoulder as the shoulder complex, the upper arm
// relative to the chest — the sessions also shrug the clavicle (up to
// ~11°), which no sensor measures: the upper-arm IMU sees the sum of
// clavicle and glenohumeral rotation and the fuser, holding the clavicle
// at rest, gives it all to the glenohumeral joint. Elbow and wrist are
// their local rotations.
#pragma once

#include <Eigen/Geometry>
#include <array>

#include "fusion/frame.hpp"
#include "fusion/skeleton.hpp"
#include "sim/motion/ground_truth.hpp"

namespace demtrack::sim::test {

/// The arm joints scored: upper arm, forearm, wrist per side.
inline std::array<skel::JointIndex, 6> scored_arm_joints() {
  using skel::BodyJoint;
  using skel::HandJoint;
  using skel::joint;
  using skel::Side;
  return {joint(BodyJoint::left_upper_arm),    joint(BodyJoint::left_forearm),
          joint(Side::left, HandJoint::wrist), joint(BodyJoint::right_upper_arm),
          joint(BodyJoint::right_forearm),     joint(Side::right, HandJoint::wrist)};
}

/// The rotation error of arm joint `j` in `f` against `truth`, rad.
inline double arm_joint_error(const fusion::Frame& f, const TruthFrame& truth, skel::JointIndex j) {
  using skel::BodyJoint;
  using skel::joint;
  if (j == joint(BodyJoint::left_upper_arm) || j == joint(BodyJoint::right_upper_arm)) {
    const auto chest = joint(BodyJoint::chest);
    const Eigen::Quaterniond fused =
        f.joints[chest].world.real.conjugate() * f.joints[j].world.real;
    const Eigen::Quaterniond want =
        truth.joints[chest].world.real.conjugate() * truth.joints[j].world.real;
    return fused.angularDistance(want);
  }
  return f.joints[j].local.real.angularDistance(truth.joints[j].local);
}

}  // namespace demtrack::sim::test
