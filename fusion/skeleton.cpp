#include "fusion/skeleton.hpp"

#include <cassert>
#include <cmath>

namespace demtrack::skel {
namespace {

using Eigen::Vector3d;

constexpr std::array<std::string_view, kBodyJointCount> kBodyNames = {
    "hips",         "spine",          "chest",           "left_shoulder", "left_upper_arm",
    "left_forearm", "right_shoulder", "right_upper_arm", "right_forearm"};

constexpr std::array<std::string_view, kHandJointCount> kHandNames = {"palm",
                                                                      "wrist",
                                                                      "thumb_metacarpal",
                                                                      "thumb_proximal",
                                                                      "thumb_distal",
                                                                      "thumb_tip",
                                                                      "index_metacarpal",
                                                                      "index_proximal",
                                                                      "index_intermediate",
                                                                      "index_distal",
                                                                      "index_tip",
                                                                      "middle_metacarpal",
                                                                      "middle_proximal",
                                                                      "middle_intermediate",
                                                                      "middle_distal",
                                                                      "middle_tip",
                                                                      "ring_metacarpal",
                                                                      "ring_proximal",
                                                                      "ring_intermediate",
                                                                      "ring_distal",
                                                                      "ring_tip",
                                                                      "little_metacarpal",
                                                                      "little_proximal",
                                                                      "little_intermediate",
                                                                      "little_distal",
                                                                      "little_tip"};

// "left_palm", ... built once; string_views into it stay valid.
const std::array<std::string, kJointCount>& names() {
  static const std::array<std::string, kJointCount> all = [] {
    std::array<std::string, kJointCount> n;
    for (std::size_t i = 0; i < kBodyJointCount; ++i) n[i] = std::string(kBodyNames[i]);
    for (std::size_t s = 0; s < 2; ++s) {
      for (std::size_t h = 0; h < kHandJointCount; ++h) {
        n[kBodyJointCount + s * kHandJointCount + h] =
            std::string(s == 0 ? "left_" : "right_") + std::string(kHandNames[h]);
      }
    }
    return n;
  }();
  return all;
}

// Anthropometric ratios, segment length / stature.
constexpr double kHipsHeight = 0.530;  // hip joint centre above the floor
constexpr double kHipsToSpine = 0.100;
constexpr double kSpineToChest = 0.090;
constexpr double kChestToShoulderLine = 0.098;  // hips 0.530 H, shoulders 0.818 H
constexpr double kClavicleInset = 0.020;        // sternoclavicular joint off the midline
constexpr double kShoulderWidth = 0.200;        // between the glenohumeral centres
constexpr double kUpperArm = 0.186;
constexpr double kForearm = 0.146;
constexpr double kHandLength = 0.108;
constexpr double kHandBreadth = 0.049;

// Finger bones as fractions of hand length: metacarpal, proximal,
// intermediate (0 for the thumb, which has none), distal.
struct Finger {
  HandJoint first;  // the metacarpal joint
  double lateral;   // base position across the hand, fraction of breadth (+ = thumb side)
  double spread;    // rest splay of the finger away from the hand axis, rad (+ = thumb side)
  std::array<double, 4> bones;
};
constexpr std::array<Finger, 4> kFingers = {{
    {HandJoint::index_metacarpal, 0.30, 0.05, {0.33, 0.22, 0.13, 0.09}},
    {HandJoint::middle_metacarpal, 0.10, 0.00, {0.32, 0.24, 0.15, 0.10}},
    {HandJoint::ring_metacarpal, -0.10, -0.05, {0.30, 0.22, 0.14, 0.10}},
    {HandJoint::little_metacarpal, -0.30, -0.10, {0.28, 0.17, 0.10, 0.09}},
}};
constexpr std::array<double, 3> kThumbBones = {0.22, 0.17, 0.13};  // metacarpal, proximal, distal
constexpr double kThumbLateral = 0.35;
constexpr double kThumbAngle = 0.70;  // rad between the thumb and the hand axis, towards +y
constexpr double kCarpus = 0.15;  // wrist crease to the metacarpal bases, fraction of hand length

double value_or(const std::optional<double>& v, double derived) { return v ? *v : derived; }

}  // namespace

std::optional<std::string> validate(const BodyMeasurements& m) {
  auto check = [](const char* name, double v, double lo, double hi) -> std::optional<std::string> {
    if (!std::isfinite(v) || v < lo || v > hi) {
      return std::string("body measurement '") + name + "' = " + std::to_string(v) +
             " m, expected " + std::to_string(lo) + " to " + std::to_string(hi) + " m";
    }
    return std::nullopt;
  };
  if (auto e = check("height", m.height, 1.0, 2.5)) return e;
  const std::pair<const char*, const std::optional<double>*> optional_fields[] = {
      {"shoulder_width", &m.shoulder_width},
      {"upper_arm", &m.upper_arm},
      {"forearm", &m.forearm},
      {"hand_length", &m.hand_length},
      {"hand_breadth", &m.hand_breadth}};
  for (const auto& [name, field] : optional_fields) {
    if (*field) {
      if (auto e = check(name, **field, 0.03, 0.8)) return e;
    }
  }
  return std::nullopt;
}

Skeleton Skeleton::from_measurements(const BodyMeasurements& m) {
  assert(!validate(m));
  Skeleton s;
  s.measurements_ = m;
  const double h = m.height;
  const double shoulder_width = value_or(m.shoulder_width, kShoulderWidth * h);
  const double upper_arm = value_or(m.upper_arm, kUpperArm * h);
  const double forearm = value_or(m.forearm, kForearm * h);
  const double hand_length = value_or(m.hand_length, kHandLength * h);
  const double hand_breadth = value_or(m.hand_breadth, kHandBreadth * h);

  auto set = [&](JointIndex j, JointIndex parent, std::optional<Side> side, const Vector3d& offset,
                 const Vector3d& axis, double length) {
    s.joints_[j] = JointInfo{names()[j], parent, side, offset, axis.normalized(), length};
  };
  const Vector3d up = Vector3d::UnitZ();
  set(joint(BodyJoint::hips), kNoParent, std::nullopt, Vector3d::Zero(), up, kHipsToSpine * h);
  set(joint(BodyJoint::spine), joint(BodyJoint::hips), std::nullopt, up * (kHipsToSpine * h), up,
      kSpineToChest * h);
  set(joint(BodyJoint::chest), joint(BodyJoint::spine), std::nullopt, up * (kSpineToChest * h), up,
      kChestToShoulderLine * h);

  for (const Side side : {Side::left, Side::right}) {
    const bool left = side == Side::left;
    const double sign = left ? -1.0 : 1.0;  // arms point along -x (left) or +x (right)
    const Vector3d out(sign, 0, 0);
    const JointIndex shoulder = joint(left ? BodyJoint::left_shoulder : BodyJoint::right_shoulder);
    const JointIndex upper = joint(left ? BodyJoint::left_upper_arm : BodyJoint::right_upper_arm);
    const JointIndex fore = joint(left ? BodyJoint::left_forearm : BodyJoint::right_forearm);
    const double clavicle = shoulder_width / 2 - kClavicleInset * h;
    set(shoulder, joint(BodyJoint::chest), side,
        Vector3d(sign * kClavicleInset * h, 0, kChestToShoulderLine * h), out, clavicle);
    set(upper, shoulder, side, out * clavicle, out, upper_arm);
    set(fore, upper, side, out * upper_arm, out, forearm);

    const JointIndex wrist = joint(side, HandJoint::wrist);
    set(wrist, fore, side, out * forearm, out, kCarpus * hand_length);

    // Fingers: bases across the hand (+y is the thumb side for both hands
    // in the palms-down T-pose), each splayed a little in the hand plane.
    const Vector3d across = Vector3d::UnitY();
    for (const Finger& f : kFingers) {
      const Vector3d dir = (out * std::cos(f.spread) + across * std::sin(f.spread)).normalized();
      const Vector3d base = out * (kCarpus * hand_length) + across * (f.lateral * hand_breadth);
      JointIndex parent = wrist;
      Vector3d offset = base;
      for (std::size_t b = 0; b < 4; ++b) {
        const auto j =
            joint(side, static_cast<HandJoint>(static_cast<int>(f.first) + static_cast<int>(b)));
        const double length = f.bones[b] * hand_length;
        set(j, parent, side, offset, dir, length);
        parent = j;
        offset = dir * length;
      }
      set(joint(side, static_cast<HandJoint>(static_cast<int>(f.first) + 4)), parent, side, offset,
          dir, 0.0);
    }
    const Vector3d thumb_dir =
        (out * std::cos(kThumbAngle) + across * std::sin(kThumbAngle)).normalized();
    JointIndex parent = wrist;
    Vector3d offset = out * (kCarpus * hand_length) + across * (kThumbLateral * hand_breadth);
    for (std::size_t b = 0; b < 3; ++b) {
      const auto j =
          joint(side, static_cast<HandJoint>(static_cast<int>(HandJoint::thumb_metacarpal) +
                                             static_cast<int>(b)));
      const double length = kThumbBones[b] * hand_length;
      set(j, parent, side, offset, thumb_dir, length);
      parent = j;
      offset = thumb_dir * length;
    }
    set(joint(side, HandJoint::thumb_tip), parent, side, offset, thumb_dir, 0.0);

    // The palm sits halfway along the middle metacarpal.
    const JointInfo& middle = s.joints_[joint(side, HandJoint::middle_metacarpal)];
    set(joint(side, HandJoint::palm), wrist, side,
        middle.rest_offset + middle.bone_axis * (middle.bone_length / 2), middle.bone_axis, 0.0);
  }

  // Kinematic order: the flat (OpenXR) order lists each palm before its
  // wrist, so move every palm behind its wrist.
  std::size_t k = 0;
  for (std::size_t j = 0; j < kJointCount; ++j) {
    if (j >= kBodyJointCount && (j - kBodyJointCount) % kHandJointCount == 0) continue;  // palm
    s.order_[k++] = static_cast<JointIndex>(j);
    if (j >= kBodyJointCount && (j - kBodyJointCount) % kHandJointCount == 1) {  // wrist
      s.order_[k++] = static_cast<JointIndex>(j - 1);
    }
  }
  assert(k == kJointCount);

  for (std::size_t j = 0; j < kJointCount; ++j) {
    const JointInfo& info = s.joints_[j];
    if (j < kBodyJointCount) {
      s.openxr_axes_[j] = Eigen::Quaterniond::Identity();
      continue;
    }
    // OpenXR: +Z points back along the bone, +Y out of the back of the hand
    // (+z of the palms-down rest pose), X completes a right-handed frame.
    const Vector3d z = -info.bone_axis;
    const Vector3d y = (up - up.dot(z) * z).normalized();
    Eigen::Matrix3d r;
    r.col(0) = y.cross(z);
    r.col(1) = y;
    r.col(2) = z;
    s.openxr_axes_[j] = Eigen::Quaterniond(r).normalized();
  }
  return s;
}

std::optional<JointIndex> Skeleton::find(std::string_view name) const {
  for (std::size_t j = 0; j < kJointCount; ++j) {
    if (joints_[j].name == name) return static_cast<JointIndex>(j);
  }
  return std::nullopt;
}

double standing_hips_height(const BodyMeasurements& m) { return kHipsHeight * m.height; }

void forward_kinematics(const Skeleton& s, const dem::DualQuat& root,
                        std::span<const Eigen::Quaterniond, kJointCount> local_rotation,
                        std::span<dem::DualQuat, kJointCount> world) {
  for (const JointIndex j : s.kinematic_order()) {
    const JointInfo& info = s.info(j);
    const dem::DualQuat local = dem::from_rotation_translation(local_rotation[j], info.rest_offset);
    world[j] = (info.parent == kNoParent ? root : world[info.parent]) * local;
  }
}

std::string_view joint_name(JointIndex j) { return names()[j]; }

std::string_view hand_joint_name(HandJoint j) { return kHandNames[static_cast<std::size_t>(j)]; }

}  // namespace demtrack::skel
