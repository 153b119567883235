// Which of our joints a VMC receiver gets, under which Unity
// HumanBodyBones name, and relative to which of our joints.
//
// Unity's humanoid has no finger metacarpals and no palm: the first bone
// of each finger (IndexProximal, …) hangs directly off the Hand. So a
// VMC bone is a chain of our joints: `joint` is the joint whose frame the
// bone is, `parent` the joint whose frame Unity's parent bone is, and the
// bone's local pose is the product of our local poses from parent
// (exclusive) down to joint (inclusive). For the thumb, Unity's
// ThumbProximal is the first bone off the hand, i.e. anatomically (and in
// OpenXR) the thumb metacarpal, so the thumb maps one bone "down":
//   ThumbProximal ← thumb_metacarpal, ThumbIntermediate ← thumb_proximal,
//   ThumbDistal ← thumb_distal.
// The other fingers map by name; their metacarpal rotation is folded into
// the proximal bone (Unity's Hand carries the palm).
#pragma once

#include <span>
#include <string_view>

#include "daemon/outputs/output_options.hpp"
#include "fusion/skeleton.hpp"

namespace demtrack::daemon::vmc {

struct BoneMapping {
  std::string_view unity_name;  ///< HumanBodyBones name, e.g. "LeftIndexProximal"
  skel::JointIndex joint;       ///< our joint whose frame the bone is
  skel::JointIndex parent;      ///< our joint of Unity's parent bone (kNoParent: the VMC root)
};

/// Performer mode: Hips, Spine, Chest, both arms (Shoulder, UpperArm,
/// LowerArm, Hand) and all 15 finger bones per hand: 41 bones.
std::span<const BoneMapping> performer_bones();

/// Assistant mode: LeftHand/RightHand and the finger bones: 32 bones.
std::span<const BoneMapping> assistant_bones();

std::span<const BoneMapping> bones_for(VmcOptions::Mode mode);

/// The mapping whose Unity name is `name`, or nullptr (performer set).
const BoneMapping* find_bone(std::string_view unity_name);

}  // namespace demtrack::daemon::vmc
