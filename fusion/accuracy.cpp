#include "fusion/accuracy.hpp"

#include <cmath>
#include <limits>

namespace demtrack::fusion {

namespace {

using skel::BodyJoint;
using skel::HandJoint;
using skel::joint;
using skel::JointIndex;
using skel::Side;

constexpr std::array<JointIndex, 6> kArm = {
    joint(BodyJoint::left_upper_arm),    joint(BodyJoint::left_forearm),
    joint(Side::left, HandJoint::wrist), joint(BodyJoint::right_upper_arm),
    joint(BodyJoint::right_forearm),     joint(Side::right, HandJoint::wrist)};

constexpr std::size_t kFingersPerHand = skel::kHandJointCount - 2;  // not palm, wrist

constexpr std::array<JointIndex, 2 * kFingersPerHand> finger_joints() {
  std::array<JointIndex, 2 * kFingersPerHand> out{};
  std::size_t n = 0;
  for (const Side side : {Side::left, Side::right}) {
    for (std::size_t h = static_cast<std::size_t>(HandJoint::thumb_metacarpal);
         h < skel::kHandJointCount; ++h)
      out[n++] = joint(side, static_cast<HandJoint>(h));
  }
  return out;
}
constexpr std::array<JointIndex, 2 * kFingersPerHand> kFingers = finger_joints();

constexpr std::array<JointIndex, 2> kWrists = {joint(Side::left, HandJoint::wrist),
                                               joint(Side::right, HandJoint::wrist)};

// The shoulder (clavicle) above an upper arm; kNoParent for any other joint.
JointIndex clavicle_of(JointIndex j) {
  if (j == joint(BodyJoint::left_upper_arm)) return joint(BodyJoint::left_shoulder);
  if (j == joint(BodyJoint::right_upper_arm)) return joint(BodyJoint::right_shoulder);
  return skel::kNoParent;
}

// Geodesic angle of a (not necessarily unit) quaternion, rad in [0, π];
// atan2 keeps small angles exact where acos(w) loses half the digits.
double angle_of(const Eigen::Vector4d& xyzw) {
  return 2 * std::atan2(xyzw.head<3>().norm(), std::abs(xyzw.w()));
}

double mean_of(const std::vector<JointAccuracy>& joints, double JointAccuracy::*field) {
  double sum = 0;
  std::size_t n = 0;
  for (const JointAccuracy& a : joints) {
    if (!a.moving || a.frames == 0) continue;
    sum += a.*field;
    ++n;
  }
  return n ? sum / static_cast<double>(n) : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace

ScoringFrame scoring_frame(const Frame& f) {
  ScoringFrame s;
  for (std::size_t j = 0; j < skel::kJointCount; ++j) {
    s.rotation[j] = f.joints[j].local.real;
    s.angular_velocity[j] = f.joints[j].twist.ang;
  }
  const dem::DualQuat to_hips = dem::inverse(f.joints[joint(BodyJoint::hips)].world);
  for (std::size_t side = 0; side < 2; ++side)
    s.hand_position[side] = dem::translation(to_hips * f.joints[kWrists[side]].world);
  return s;
}

std::array<Eigen::Vector3d, 2> hand_positions(
    const skel::Skeleton& skeleton, std::span<const Eigen::Quaterniond, skel::kJointCount> rotation,
    std::span<const Eigen::Vector3d, skel::kJointCount> offset) {
  std::array<Eigen::Quaterniond, skel::kJointCount> q;
  std::array<Eigen::Vector3d, skel::kJointCount> p;
  for (const JointIndex j : skeleton.kinematic_order()) {
    const JointIndex parent = skeleton.info(j).parent;
    if (parent == skel::kNoParent) {  // the hips: the frame positions are given in
      q[j] = Eigen::Quaterniond::Identity();
      p[j] = Eigen::Vector3d::Zero();
      continue;
    }
    p[j] = p[parent] + q[parent] * offset[j];
    q[j] = q[parent] * rotation[j];
  }
  return {p[kWrists[0]], p[kWrists[1]]};
}

bool finite(const ScoringFrame& f) {
  for (std::size_t j = 0; j < skel::kJointCount; ++j) {
    if (!f.rotation[j].coeffs().allFinite() || !f.angular_velocity[j].allFinite()) return false;
  }
  return f.hand_position[0].allFinite() && f.hand_position[1].allFinite();
}

std::span<const JointIndex> scored_arm_joints() { return kArm; }
std::span<const JointIndex> scored_finger_joints() { return kFingers; }

Eigen::Quaterniond scored_rotation(const ScoringFrame& f, JointIndex j) {
  const JointIndex clavicle = clavicle_of(j);
  if (clavicle == skel::kNoParent) return f.rotation[j];
  return f.rotation[clavicle] * f.rotation[j];
}

Eigen::Vector3d scored_angular_velocity(const ScoringFrame& f, JointIndex j) {
  const JointIndex clavicle = clavicle_of(j);
  if (clavicle == skel::kNoParent) return f.angular_velocity[j];
  // Relative rates add once expressed in one frame: the upper arm's is in
  // the clavicle's frame, which the clavicle's rotation maps into the chest's.
  return f.angular_velocity[clavicle] + f.rotation[clavicle] * f.angular_velocity[j];
}

Eigen::Quaterniond rotation_error(const ScoringFrame& fused, const ScoringFrame& truth,
                                  JointIndex j) {
  return scored_rotation(truth, j).conjugate() * scored_rotation(fused, j);
}

double rotation_error_angle(const ScoringFrame& fused, const ScoringFrame& truth, JointIndex j) {
  return angle_of(rotation_error(fused, truth, j).coeffs());
}

AccuracyScore::AccuracyScore() : arm_(kArm.size()), fingers_(kFingers.size()) {}

void AccuracyScore::add_joint(Sums& s, const ScoringFrame& fused, const ScoringFrame& truth,
                              JointIndex j) {
  const Eigen::Vector4d c = rotation_error(fused, truth, j).coeffs();
  const double angle = angle_of(c);
  s.angle2 += angle * angle;
  // q and −q are one rotation: add the one nearer the running mean.
  const double sign =
      s.q_sum.isZero() ? (c.w() < 0 ? -1.0 : 1.0) : (s.q_sum.dot(c) < 0 ? -1.0 : 1.0);
  s.q_sum += sign * c;
  const Eigen::Vector3d w_true = scored_angular_velocity(truth, j);
  s.velocity2 += (scored_angular_velocity(fused, j) - w_true).squaredNorm();
  s.speed2 += w_true.squaredNorm();
}

void AccuracyScore::add(const ScoringFrame& fused, const ScoringFrame& truth) {
  if (!finite(fused) || !finite(truth)) {
    ++non_finite_;
    return;
  }
  ++frames_;
  for (std::size_t i = 0; i < kArm.size(); ++i) add_joint(arm_[i], fused, truth, kArm[i]);
  for (std::size_t i = 0; i < kFingers.size(); ++i)
    add_joint(fingers_[i], fused, truth, kFingers[i]);
  for (std::size_t side = 0; side < 2; ++side)
    hand2_[side] += (fused.hand_position[side] - truth.hand_position[side]).squaredNorm();
}

JointAccuracy AccuracyScore::joint_report(const Sums& s, JointIndex j) const {
  JointAccuracy a;
  a.joint = j;
  a.frames = frames_;
  if (frames_ == 0) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    a.rmse = a.offset = a.velocity_rmse = a.true_rms_speed = nan;
    return a;
  }
  const auto n = static_cast<double>(frames_);
  a.rmse = std::sqrt(s.angle2 / n);
  a.offset = angle_of(s.q_sum);  // the chordal mean's direction: no need to normalise
  a.velocity_rmse = std::sqrt(s.velocity2 / n);
  a.true_rms_speed = std::sqrt(s.speed2 / n);
  return a;
}

AccuracyReport AccuracyScore::report() const {
  AccuracyReport r;
  r.frames = frames_;
  r.non_finite = non_finite_;
  for (std::size_t i = 0; i < kArm.size(); ++i) r.arm.push_back(joint_report(arm_[i], kArm[i]));
  for (std::size_t i = 0; i < kFingers.size(); ++i) {
    JointAccuracy a = joint_report(fingers_[i], kFingers[i]);
    a.moving = a.true_rms_speed > kMovingSpeed;
    r.moving_fingers += a.moving;
    r.fingers.push_back(a);
  }
  r.arm_rmse = mean_of(r.arm, &JointAccuracy::rmse);
  r.arm_velocity_rmse = mean_of(r.arm, &JointAccuracy::velocity_rmse);
  r.finger_rmse = mean_of(r.fingers, &JointAccuracy::rmse);
  r.finger_velocity_rmse = mean_of(r.fingers, &JointAccuracy::velocity_rmse);
  for (std::size_t side = 0; side < 2; ++side) {
    r.hand_position_rmse[side] = frames_ ? std::sqrt(hand2_[side] / static_cast<double>(frames_))
                                         : std::numeric_limits<double>::quiet_NaN();
  }
  return r;
}

}  // namespace demtrack::fusion
