// The tracked skeleton: a simplified spine, both arm chains and the
// OpenXR XR_EXT_hand_tracking 26-joint hand on each side, with segment
// lengths scaled from a few body measurements.
//
// Frames. The body frame B is right-handed: +x to the trainee's right,
// +y forward, +z up, origin at the hips joint; the calibrated world frame
// of fusion/frame.hpp has +y the heading at calibration and its origin on
// the floor below the hips, which stand at standing_hips_height (they are
// not position-tracked). Every joint has a frame
// whose origin is the joint centre. In the rest pose (a T-pose: arms
// straight out sideways, palms down, fingers straight, thumbs forward)
// every joint frame is parallel to B, so a joint's local rotation is
// identity at rest and "local rotation relative to the T-pose" — what
// VMC receivers and the Agent expect — is the local rotation itself.
// The OpenXR per-joint axis convention (+Z along the bone towards the
// wrist, +Y out of the back of the hand) is a constant rotation per joint
// (openxr_axes()) for a consumer that wants it; no output applies it:
// every output sends these joint frames (docs/frames.md).
//
// A joint's pose relative to its parent is
//   σ_local = (translation rest_offset, rotation q_local),
// i.e. it maps points from the joint frame to the parent frame; lengths in
// metres. The skeleton never changes segment lengths while tracking.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "fusion/dem_core.hpp"

namespace demtrack::skel {

enum class Side : std::uint8_t { left = 0, right = 1 };

/// Body joints, parents before children.
enum class BodyJoint : std::uint8_t {
  hips = 0,        ///< root; its pose is the body frame in the world
  spine,           ///< lumbar
  chest,           ///< thoracic; parent of both shoulders
  left_shoulder,   ///< sternoclavicular (clavicle)
  left_upper_arm,  ///< glenohumeral (shoulder ball joint)
  left_forearm,    ///< elbow
  right_shoulder,
  right_upper_arm,
  right_forearm,
};
inline constexpr std::size_t kBodyJointCount = 9;

/// Hand joints in XR_EXT_hand_tracking order. The wrist joint is also the
/// end of the arm chain (its parent is the forearm).
enum class HandJoint : std::uint8_t {
  palm = 0,
  wrist,
  thumb_metacarpal,
  thumb_proximal,
  thumb_distal,
  thumb_tip,
  index_metacarpal,
  index_proximal,
  index_intermediate,
  index_distal,
  index_tip,
  middle_metacarpal,
  middle_proximal,
  middle_intermediate,
  middle_distal,
  middle_tip,
  ring_metacarpal,
  ring_proximal,
  ring_intermediate,
  ring_distal,
  ring_tip,
  little_metacarpal,
  little_proximal,
  little_intermediate,
  little_distal,
  little_tip,
};
inline constexpr std::size_t kHandJointCount = 26;

/// Flat joint index: body joints, then the left hand, then the right hand.
using JointIndex = std::uint8_t;
inline constexpr std::size_t kJointCount = kBodyJointCount + 2 * kHandJointCount;
inline constexpr JointIndex kNoParent = 0xFF;

constexpr JointIndex joint(BodyJoint j) { return static_cast<JointIndex>(j); }
constexpr JointIndex joint(Side side, HandJoint j) {
  return static_cast<JointIndex>(kBodyJointCount +
                                 static_cast<std::size_t>(side) * kHandJointCount +
                                 static_cast<std::size_t>(j));
}

/// A few body measurements (metres). Unset lengths are derived from the
/// height with standard anthropometric ratios (segment length / stature,
/// after Winter's and Drillis & Contini's tables).
struct BodyMeasurements {
  double height = 1.75;                  ///< stature, m
  std::optional<double> shoulder_width;  ///< between the shoulder ball joints, m
  std::optional<double> upper_arm;       ///< shoulder ball joint to elbow, m
  std::optional<double> forearm;         ///< elbow to wrist, m
  std::optional<double> hand_length;     ///< wrist crease to middle fingertip, m
  std::optional<double> hand_breadth;    ///< across the metacarpal heads, m
};

/// The hips joint's height above the floor when standing upright, m: 0.530
/// of stature (the hip joint centre, Drillis & Contini; the skeleton's
/// trunk ratios start there). The hips are not position-tracked: the
/// fused frames stand them this high above the world origin, which is on
/// the floor below them (fusion/frame.hpp).
double standing_hips_height(const BodyMeasurements& m);

/// Empty when the measurements are plausible; else a message naming the
/// field and the range expected.
std::optional<std::string> validate(const BodyMeasurements& m);

struct JointInfo {
  std::string_view name;  ///< snake_case: "left_upper_arm", "right_index_distal", ...
  JointIndex parent = kNoParent;
  std::optional<Side> side;     ///< none for the spine
  Eigen::Vector3d rest_offset;  ///< joint origin in the parent joint's frame at rest, m
  /// Unit direction of the bone that starts at this joint, in its own
  /// frame at rest (= body frame at rest); the twist axis of its limits.
  /// Tips and the palm carry their parent's direction.
  Eigen::Vector3d bone_axis;
  double bone_length = 0;  ///< m, to the child along bone_axis (0 for tips)
};

class Skeleton {
 public:
  /// Builds the skeleton for `m`. Precondition: validate(m) is empty.
  static Skeleton from_measurements(const BodyMeasurements& m);

  const JointInfo& info(JointIndex j) const { return joints_[j]; }
  std::span<const JointInfo, kJointCount> joints() const { return joints_; }
  const BodyMeasurements& measurements() const { return measurements_; }

  /// All joints with every parent before its children (the flat order
  /// does not do that: OpenXR lists the palm before the wrist).
  std::span<const JointIndex, kJointCount> kinematic_order() const { return order_; }

  /// The joint's name → index, or nullopt.
  std::optional<JointIndex> find(std::string_view name) const;

  /// The constant rotation from a hand joint's OpenXR-convention frame
  /// (+Z along the bone towards the wrist, +Y out of the back of the hand,
  /// X = Y × Z) to our joint frame; identity for body joints.
  const Eigen::Quaterniond& openxr_axes(JointIndex j) const { return openxr_axes_[j]; }

 private:
  std::array<JointInfo, kJointCount> joints_{};
  std::array<Eigen::Quaterniond, kJointCount> openxr_axes_{};
  std::array<JointIndex, kJointCount> order_{};
  BodyMeasurements measurements_;
};

/// World poses from local rotations: world[j] = world[parent] * σ_local(j),
/// with world[hips] = root * σ_local(hips). `local_rotation[j]` maps the
/// joint frame to its parent frame (identity = rest). Unit quaternions.
void forward_kinematics(const Skeleton& s, const dem::DualQuat& root,
                        std::span<const Eigen::Quaterniond, kJointCount> local_rotation,
                        std::span<dem::DualQuat, kJointCount> world);

/// Snake_case name of a hand joint without its side ("index_proximal").
std::string_view hand_joint_name(HandJoint j);

/// Snake_case name of a joint (same as Skeleton::info(j).name).
std::string_view joint_name(JointIndex j);

}  // namespace demtrack::skel
