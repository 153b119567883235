// The true kinematic state of every joint, from a motion, at any time:
// what simulated sensors are generated from and what accuracy is scored
// against.
//
// Derivatives come from central differences of the motion's poses over a
// small step (h = 1 ms for acceleration, 0.1 ms for angular rate); motions
// are C² smooth, so the truncation error is O(h²) — below 1e-5 rad/s and
// 1e-4 m/s² for the scripted motions, far under any sensor noise.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>

#include "fusion/accuracy.hpp"
#include "fusion/dem.hpp"
#include "fusion/skeleton.hpp"
#include "sim/motion/motion.hpp"

namespace demtrack::sim {

struct JointTruth {
  dem::DualQuat world;       ///< joint frame → world (ENU), m
  Eigen::Quaterniond local;  ///< joint frame → parent frame
  Eigen::Vector3d
      omega_local;  ///< angular velocity relative to the parent, in the parent frame, rad/s
  Eigen::Vector3d omega_world;  ///< angular velocity in the world frame, rad/s
  Eigen::Vector3d velocity;     ///< velocity of the joint origin, world, m/s
  Eigen::Vector3d
      acceleration;  ///< acceleration of the joint origin, world, m/s² (gravity not included)
};

struct TruthFrame {
  double t = 0;  ///< s since the motion started
  std::array<JointTruth, skel::kJointCount> joints;
};

/// World poses of every joint at time t.
std::array<dem::DualQuat, skel::kJointCount> world_poses(const Motion& m, const skel::Skeleton& s,
                                                         double t);

/// Full kinematic truth at time t.
TruthFrame truth_at(const Motion& m, const skel::Skeleton& s, double t);

/// The truth as accuracy scoring takes it (fusion/accuracy.hpp): local
/// rotations, angular velocities relative to the parents (rad/s), the
/// wrists' positions in the hips' frame (m).
fusion::ScoringFrame scoring_frame(const TruthFrame& truth);

/// Angular velocity ω (rad/s, in the frame the quaternions map into) with
/// q(t+h) = exp(ω 2h) q(t−h), from two samples 2h apart.
Eigen::Vector3d angular_rate(const Eigen::Quaterniond& before, const Eigen::Quaterniond& after,
                             double two_h);

}  // namespace demtrack::sim
