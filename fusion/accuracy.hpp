// Accuracy of fused frames against ground truth: the one definition the
// simulator's accuracy tests and `demtrack accuracy` share.
//
// What is scored, per joint j and per frame pair (fused, true):
//   rotation     the geodesic angle of the error rotation e = q_true⁻¹ q_fused
//                (rad), q the joint's scored rotation (below); e is expressed
//                in the joint's own frame, where a constant mounting or
//                calibration error stays constant.
//   offset       the constant part of that error: the angle (rad) of the
//                chordal mean of the e's (their quaternions summed with signs
//                aligned to the running sum, then normalised), so a constant
//                offset scores its angle and zero-mean noise scores ~0.
//   velocity     |ω_fused − ω_true| (rad/s), ω the joint's angular velocity
//                relative to the frame its scored rotation maps into,
//                expressed in that frame; beside it the true RMS speed |ω_true|
//                (what the error is to be read against).
//   hand         the wrist (hand root) position error (m), both positions in
//                the hips' frame (see ScoringFrame::hand_position).
//
// Scored rotation. The six arm joints are the upper arm relative to the
// chest, the elbow (forearm) and the wrist relative to their parents. The
// upper arm is scored against the chest because no sensor measures the
// clavicle: the simulated sessions shrug it (up to ~11°), the upper-arm IMU
// sees clavicle and glenohumeral rotation together and the fuser, holding
// the clavicle at rest, gives it all to the glenohumeral joint — scoring
// the two separately would count the shrug twice. Every other joint is its
// local rotation (joint frame → parent frame).
//
// Finger joints: every hand joint but the palm and the wrist; the means
// count only those that move in the truth (kMovingSpeed).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "fusion/frame.hpp"
#include "fusion/skeleton.hpp"

namespace demtrack::fusion {

/// A finger joint "moves" when its true RMS angular speed is above this
/// (rad/s; 1°/s). The simulator's truth rates come from central differences
/// accurate to ~1e-5 rad/s, so a joint it holds still (the tips, most
/// metacarpals) reads ~0, while every finger motion of the sessions runs at
/// tens of °/s: the threshold separates the two by orders of magnitude either
/// way. A still joint is left out of the means because its error says how
/// well the fuser holds a constant, not how it tracks.
inline constexpr double kMovingSpeed = 0.017453292519943295;

/// What scoring takes of one frame, fused or true.
struct ScoringFrame {
  /// Per joint the local rotation: joint frame → parent frame (unit;
  /// identity = rest pose); the hips' maps into the hips' reference.
  std::array<Eigen::Quaterniond, skel::kJointCount> rotation;
  /// Per joint the angular velocity relative to its parent, in the parent
  /// frame (rad/s): JointState::twist.ang.
  std::array<Eigen::Vector3d, skel::kJointCount> angular_velocity;
  /// The wrists' origins [left, right] in the hips' joint frame (m): the
  /// hips' own pose is left out because recordings do not carry where the
  /// simulator placed the body in the room (its truth's hips pose is the
  /// local one, and the fuser's hips, with no torso IMU, is the world's
  /// origin), so the hips' frame is the one both sides share.
  std::array<Eigen::Vector3d, 2> hand_position;
};

/// From a fused (or any) frame: local.real, twist.ang, and the wrists'
/// positions from the world poses relative to the hips' world pose.
ScoringFrame scoring_frame(const Frame& f);

/// Forward kinematics of local poses into the hands' positions in the hips'
/// frame (m): `rotation` as in ScoringFrame, `offset[j]` joint j's origin in
/// its parent's frame (m), the hips' ignored.
std::array<Eigen::Vector3d, 2> hand_positions(
    const skel::Skeleton& skeleton, std::span<const Eigen::Quaterniond, skel::kJointCount> rotation,
    std::span<const Eigen::Vector3d, skel::kJointCount> offset);

/// True when every number in `f` is finite.
bool finite(const ScoringFrame& f);

/// The six arm joints scored, in this order: left upper arm, forearm,
/// wrist, then the right ones.
std::span<const skel::JointIndex> scored_arm_joints();
/// The finger joints scored (every hand joint but palm and wrist), left
/// hand then right, in XR_EXT_hand_tracking order.
std::span<const skel::JointIndex> scored_finger_joints();

/// Joint j's scored rotation (see the top of this file): the upper arms'
/// maps the upper-arm frame into the chest frame, every other joint's is
/// its local rotation.
Eigen::Quaterniond scored_rotation(const ScoringFrame& f, skel::JointIndex j);
/// The angular velocity (rad/s) that goes with scored_rotation(): the upper
/// arms' relative to the chest in the chest frame, ω_shoulder + q_shoulder
/// ω_upper_arm; every other joint's relative to its parent in the parent frame.
Eigen::Vector3d scored_angular_velocity(const ScoringFrame& f, skel::JointIndex j);

/// The error rotation q_true⁻¹ q_fused of joint j (in the joint's frame).
Eigen::Quaterniond rotation_error(const ScoringFrame& fused, const ScoringFrame& truth,
                                  skel::JointIndex j);
/// Its geodesic angle, rad in [0, π].
double rotation_error_angle(const ScoringFrame& fused, const ScoringFrame& truth,
                            skel::JointIndex j);

/// One joint's scores over the frames added.
struct JointAccuracy {
  skel::JointIndex joint = 0;
  std::uint64_t frames = 0;
  double rmse = 0;            ///< rotation error RMS, rad
  double offset = 0;          ///< angle of the mean error rotation, rad
  double velocity_rmse = 0;   ///< angular-velocity error RMS, rad/s
  double true_rms_speed = 0;  ///< RMS of the true angular speed, rad/s
  bool moving = true;         ///< true_rms_speed > kMovingSpeed (always true for arm joints)
};

struct AccuracyReport {
  std::uint64_t frames = 0;            ///< frame pairs scored
  std::uint64_t non_finite = 0;        ///< pairs left out: a number in either was not finite
  std::vector<JointAccuracy> arm;      ///< scored_arm_joints() order
  std::vector<JointAccuracy> fingers;  ///< scored_finger_joints() order
  /// Means over the six arm joints of their RMSEs (rad, rad/s); NaN with no frames.
  double arm_rmse = 0, arm_velocity_rmse = 0;
  /// Means over the moving finger joints (rad, rad/s); NaN when none moves.
  double finger_rmse = 0, finger_velocity_rmse = 0;
  std::size_t moving_fingers = 0;
  /// Wrist position error RMS [left, right], m.
  std::array<double, 2> hand_position_rmse{};
};

/// Accumulates frame pairs; report() at any time.
class AccuracyScore {
 public:
  AccuracyScore();
  /// Scores one pair; a pair with a non-finite number is counted, not scored.
  void add(const ScoringFrame& fused, const ScoringFrame& truth);
  AccuracyReport report() const;

 private:
  struct Sums {
    double angle2 = 0, velocity2 = 0, speed2 = 0;
    Eigen::Vector4d q_sum = Eigen::Vector4d::Zero();  // x y z w, sign-aligned
  };
  void add_joint(Sums& s, const ScoringFrame& fused, const ScoringFrame& truth, skel::JointIndex j);
  JointAccuracy joint_report(const Sums& s, skel::JointIndex j) const;

  std::uint64_t frames_ = 0, non_finite_ = 0;
  std::vector<Sums> arm_, fingers_;
  std::array<double, 2> hand2_{};
};

}  // namespace demtrack::fusion
