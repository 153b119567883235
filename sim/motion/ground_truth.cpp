#include "sim/motion/ground_truth.hpp"

namespace demtrack::sim {
namespace {

constexpr double kRateStep = 1e-4;   // s, for angular rates
constexpr double kAccelStep = 1e-3;  // s, for accelerations

std::array<Eigen::Quaterniond, skel::kJointCount> locals(const Motion& m, const skel::Skeleton& s,
                                                         double t) {
  return m.pose(s, t).local;
}

}  // namespace

std::array<dem::DualQuat, skel::kJointCount> world_poses(const Motion& m, const skel::Skeleton& s,
                                                         double t) {
  const BodyPose p = m.pose(s, t);
  std::array<dem::DualQuat, skel::kJointCount> w;
  skel::forward_kinematics(s, p.root, p.local, w);
  return w;
}

Eigen::Vector3d angular_rate(const Eigen::Quaterniond& before, const Eigen::Quaterniond& after,
                             double two_h) {
  // Spatial rate: after = exp(ω Δt) before → ω = log(after before⁻¹) / Δt.
  return dem::log_rot(after * before.conjugate()) / two_h;
}

TruthFrame truth_at(const Motion& m, const skel::Skeleton& s, double t) {
  TruthFrame f;
  f.t = t;
  const BodyPose p = m.pose(s, t);
  std::array<dem::DualQuat, skel::kJointCount> w;
  skel::forward_kinematics(s, p.root, p.local, w);
  const auto w_before = world_poses(m, s, t - kRateStep);
  const auto w_after = world_poses(m, s, t + kRateStep);
  const auto l_before = locals(m, s, t - kRateStep);
  const auto l_after = locals(m, s, t + kRateStep);
  const auto a_before = world_poses(m, s, t - kAccelStep);
  const auto a_after = world_poses(m, s, t + kAccelStep);
  for (std::size_t j = 0; j < skel::kJointCount; ++j) {
    JointTruth& jt = f.joints[j];
    jt.world = w[j];
    jt.local = p.local[j];
    jt.omega_local = angular_rate(l_before[j], l_after[j], 2 * kRateStep);
    jt.omega_world = angular_rate(w_before[j].real, w_after[j].real, 2 * kRateStep);
    const Eigen::Vector3d x0 = dem::translation(a_before[j]);
    const Eigen::Vector3d x1 = dem::translation(w[j]);
    const Eigen::Vector3d x2 = dem::translation(a_after[j]);
    jt.velocity = (dem::translation(w_after[j]) - dem::translation(w_before[j])) / (2 * kRateStep);
    jt.acceleration = (x2 - 2 * x1 + x0) / (kAccelStep * kAccelStep);
  }
  return f;
}

fusion::ScoringFrame scoring_frame(const TruthFrame& truth) {
  fusion::ScoringFrame s;
  for (std::size_t j = 0; j < skel::kJointCount; ++j) {
    s.rotation[j] = truth.joints[j].local;
    s.angular_velocity[j] = truth.joints[j].omega_local;
  }
  const dem::DualQuat to_hips =
      dem::inverse(truth.joints[skel::joint(skel::BodyJoint::hips)].world);
  for (const skel::Side side : {skel::Side::left, skel::Side::right}) {
    s.hand_position[static_cast<std::size_t>(side)] =
        dem::translation(to_hips * truth.joints[skel::joint(side, skel::HandJoint::wrist)].world);
  }
  return s;
}

}  // namespace demtrack::sim
