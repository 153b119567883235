#include "sim/bvh/arm_retarget.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>

namespace demtrack::sim {
namespace {

using Eigen::Quaterniond;
using Eigen::Vector3d;

const Vector3d kForward = Vector3d::UnitY();
const Vector3d kPalmward = -Vector3d::UnitZ();
// Below this bend (rad) a frame says too little about the elbow's plane.
constexpr double kStraightElbow = 20.0 * std::numbers::pi / 180.0;

Quaterniond about(const Vector3d& axis, double angle) {
  return Quaterniond(Eigen::AngleAxisd(angle, axis));
}

// Signed angle of the rotation q about `axis`, assuming q turns about it.
double angle_about(const Quaterniond& q, const Vector3d& axis) {
  double a = 2.0 * std::atan2(q.vec().dot(axis), q.w());
  if (a > std::numbers::pi) a -= 2.0 * std::numbers::pi;
  if (a < -std::numbers::pi) a += 2.0 * std::numbers::pi;
  return a;
}

}  // namespace

namespace {

struct ArmAxes {
  Vector3d b;   // the forearm's (= upper arm's = hand's) bone axis
  Vector3d pa;  // elbow flexion axis, upper arm frame
  Vector3d e;   // where positive flexion moves the forearm
};

std::optional<ArmAxes> arm_axes(const skel::Skeleton& s, skel::Side side) {
  using BJ = skel::BodyJoint;
  const bool left = side == skel::Side::left;
  const Vector3d& b = s.info(skel::joint(left ? BJ::left_forearm : BJ::right_forearm)).bone_axis;
  const Vector3d& bu =
      s.info(skel::joint(left ? BJ::left_upper_arm : BJ::right_upper_arm)).bone_axis;
  const Vector3d& bh = s.info(skel::joint(side, skel::HandJoint::wrist)).bone_axis;
  if (b.dot(bu) < 1.0 - 1e-9 || b.dot(bh) < 1.0 - 1e-9) return std::nullopt;
  ArmAxes x;
  x.b = b;
  x.pa = b.cross(kForward).normalized();
  x.e = x.pa.cross(b);
  return x;
}

}  // namespace

double elbow_hinge_turn(const skel::Skeleton& s, skel::Side side,
                        const std::vector<Quaterniond>& forearm) {
  const auto x = arm_axes(s, side);
  if (!x) return 0.0;
  // Each bent frame's turn ψ (the forearm's bend direction against our
  // flexion direction, about the bone), averaged as 2ψ: ψ and ψ ± π are
  // the same hinge (a hyperextended elbow bends the other way).
  double sin_sum = 0, cos_sum = 0;
  for (const Quaterniond& q : forearm) {
    const Vector3d d = q * x->b;
    const Vector3d p = d - d.dot(x->b) * x->b;
    const double bend = std::asin(std::min(1.0, p.norm()));
    if (bend < kStraightElbow) continue;
    const double psi = std::atan2(x->b.dot(x->e.cross(p)), x->e.dot(p));
    const double w = p.squaredNorm();
    sin_sum += w * std::sin(2 * psi);
    cos_sum += w * std::cos(2 * psi);
  }
  if (sin_sum == 0 && cos_sum == 0) return 0.0;
  return 0.5 * std::atan2(sin_sum, cos_sum);
}

void fit_arm_to_joints(const skel::Skeleton& s, skel::Side side, double hinge_turn,
                       Quaterniond* upper_arm, Quaterniond& forearm, Quaterniond* wrist) {
  const auto x = arm_axes(s, side);
  if (!x) return;
  const Vector3d& b = x->b;
  const Vector3d& bh = b;

  // 1. The upper arm turns about its bone by the clip's hinge turn, the
  // forearm back by as much: its world rotation is unchanged.
  if (upper_arm != nullptr && hinge_turn != 0.0) {
    *upper_arm = (*upper_arm * about(b, hinge_turn)).normalized();
    forearm = (about(b, -hinge_turn) * forearm).normalized();
  }
  if (wrist == nullptr) return;

  // 2. wrist = twist(b, τ) · flexion(pw, f) · deviation(cw, v).
  const Vector3d pw = bh.cross(kPalmward).normalized();
  const Vector3d cw = bh.cross(kForward).normalized();
  const double sign = pw.cross(cw).dot(b);  // ±1: pw × cw = ±b
  const Vector3d g = *wrist * cw;
  const double f = std::asin(std::clamp(sign * g.dot(b), -1.0, 1.0));

  const double tau = std::atan2(b.dot(cw.cross(g)), cw.dot(g));
  const Quaterniond twist_and_flexion = about(b, tau) * about(pw, f);
  const double v = angle_about(twist_and_flexion.conjugate() * *wrist, cw);
  // Near ±90° of flexion twist and deviation are one rotation (gimbal
  // lock) and τ is undefined: the move fades out there (fully beyond 78°),
  // so the forearm never jumps; the wrist then keeps its own twist.
  const double keep = std::clamp((std::cos(f) - 0.2) / 0.3, 0.0, 1.0);
  const double moved = tau * keep * keep * (3.0 - 2.0 * keep);
  forearm = (forearm * about(b, moved)).normalized();
  *wrist = moved == tau ? (about(pw, f) * about(cw, v)).normalized()
                        : (about(b, -moved) * *wrist).normalized();
}

}  // namespace demtrack::sim
