#include "fusion/joint_limits.hpp"

#include <algorithm>
#include <cmath>

#include "fusion/dem.hpp"

namespace demtrack::fusion {

using skel::BodyJoint;
using skel::HandJoint;
using skel::joint;
using skel::Side;

std::array<JointLimit, skel::kJointCount> default_joint_limits() {
  std::array<JointLimit, skel::kJointCount> l{};
  l[joint(BodyJoint::spine)] = {0.8, -0.6, 0.6, 0.1};
  l[joint(BodyJoint::chest)] = {0.8, -0.6, 0.6, 0.1};
  for (const Side side : {Side::left, Side::right}) {
    const bool left = side == Side::left;
    l[joint(left ? BodyJoint::left_shoulder : BodyJoint::right_shoulder)] = {0.9, -0.4, 0.4, 0.1};
    l[joint(left ? BodyJoint::left_upper_arm : BodyJoint::right_upper_arm)] = {2.7, -2.1, 2.1,
                                                                               0.15};
    l[joint(left ? BodyJoint::left_forearm : BodyJoint::right_forearm)] = {2.6, -2.0, 2.0, 0.15};
    // The wrist bends in flexion then deviation (anat::set_arm); large
    // combinations of the two (80° with 30°) read as up to ~50° of twist
    // in the swing-twist split this limit uses.
    l[joint(side, HandJoint::wrist)] = {1.5, -0.9, 0.9, 0.1};
    for (std::size_t h = static_cast<std::size_t>(HandJoint::thumb_metacarpal);
         h < skel::kHandJointCount; ++h) {
      l[joint(side, static_cast<HandJoint>(h))] = {2.0, -0.35, 0.35, 0.08};
    }
  }
  return l;
}

void swing_twist(const Eigen::Quaterniond& q, const Eigen::Vector3d& bone, Eigen::Vector3d* swing,
                 double* twist) {
  const double along = q.vec().dot(bone);
  Eigen::Quaterniond t(q.w(), along * bone.x(), along * bone.y(), along * bone.z());
  const double n = t.norm();
  // A swing of exactly π leaves no twist component: take the identity.
  t = n > 1e-300 ? Eigen::Quaterniond(t.coeffs() / n) : Eigen::Quaterniond::Identity();
  *twist = 2.0 * std::atan2(t.vec().dot(bone), t.w());
  if (*twist > M_PI) *twist -= 2 * M_PI;
  if (*twist < -M_PI) *twist += 2 * M_PI;
  *swing = dem::log_rot(q * t.conjugate());
}

double soft_clamp(double value, double max, double softness) {
  if (softness <= 0) return std::min(value, max);
  const double knee = max - softness;
  if (value <= knee) return value;
  return knee + softness * std::tanh((value - knee) / softness);
}

LimitResult apply_limit(const Eigen::Quaterniond& q, const Eigen::Vector3d& bone,
                        const JointLimit& limit) {
  Eigen::Vector3d swing;
  double twist = 0;
  swing_twist(q, bone, &swing, &twist);
  const double angle = swing.norm();
  const double limited_angle = soft_clamp(angle, limit.swing_max, limit.softness);
  const double limited_twist = twist > 0 ? soft_clamp(twist, limit.twist_max, limit.softness)
                                         : -soft_clamp(-twist, -limit.twist_min, limit.softness);
  LimitResult r;
  r.active = limited_angle != angle || limited_twist != twist;
  if (!r.active) {
    r.rotation = q;
    return r;
  }
  const Eigen::Vector3d limited_swing = angle > 0 ? swing * (limited_angle / angle) : swing;
  r.rotation = (dem::exp_rot(limited_swing) * dem::exp_rot(bone * limited_twist)).normalized();
  return r;
}

namespace {

// The angle below which soft_clamp(value, max, softness) returns value.
double knee(double max, double softness) { return softness <= 0 ? max : max - softness; }

}  // namespace

LimitInterior limit_interior(const JointLimit& limit) {
  // Margins: 1e-7 rad on each angle, against rounding of order 1e-15 in
  // both this test and the split it stands in for.
  constexpr double kMargin = 1e-7;
  LimitInterior r;
  const double swing = knee(limit.swing_max, limit.softness) - kMargin;
  if (swing > 0) {
    // σ < π is all a split can give; a knee at or beyond it never binds.
    const double c = swing >= M_PI ? 0.0 : std::cos(0.5 * swing);
    r.min_cos2_half_swing = c * c;
  }
  const double twist =
      std::min(knee(limit.twist_max, limit.softness), knee(-limit.twist_min, limit.softness)) -
      kMargin;
  if (twist > 0) {
    // With w > 0 the split's twist is inside (−π, π): a knee beyond never binds.
    const double t = twist >= M_PI ? HUGE_VAL : std::tan(0.5 * twist);
    r.max_tan2_half_twist = t * t;
  }
  return r;
}

LimitResult apply_limit(const Eigen::Quaterniond& q, const Eigen::Vector3d& bone,
                        const JointLimit& limit, const LimitInterior& interior) {
  const double w = q.w();
  const double along = q.vec().dot(bone);
  const double w2 = w * w;
  const double a2 = along * along;
  // Comparisons are false for NaN, so non-finite input takes the full path.
  if (w > 0 && a2 <= interior.max_tan2_half_twist * w2 &&
      w2 + a2 >= interior.min_cos2_half_swing * q.squaredNorm()) {
    return {q, false};
  }
  return apply_limit(q, bone, limit);
}

}  // namespace demtrack::fusion
