// Which BVH joint drives which of our joints, found from the joint names
// and the hierarchy, for the naming families mocap files come in:
//   ours           our skeleton's names (what `demtrack export-bvh` writes)
//   CMU            ASF-converted names: LeftShoulder/LeftArm/LeftForeArm/
//                  LeftHand, or LeftCollar/LeftShoulder/LeftElbow/LeftWrist
//                  (+ lhand), LHipJoint, LThumb, lowerback, Spine1, …
//   _L/_R          suffixed names: Shoulder_L, UpperArm_L, LowerArm_L, Hand_L
//   Mixamo         mixamorig:LeftArm, mixamorig:LeftHandIndex1, … (any
//                  "namespace:" prefix is dropped)
//   Unity          HumanBodyBones: LeftUpperArm, LeftLowerArm, LeftHand,
//                  LeftIndexProximal, UpperChest, …
// Sides come from a Left/Right prefix or suffix, an L/R prefix before a
// capital (LHipJoint), or an _L/.L/_R/.R suffix; case and separators are
// ignored. Arms and fingers map by name ("Shoulder" is the clavicle unless
// the same side also has a Collar/Clavicle, as in CMU's LeftCollar →
// LeftShoulder → LeftElbow). The trunk maps by structure: the hips are
// the joint named Hips/Pelvis (else the root), the chest is where both
// arms branch off, the spine is the hips' child on the way to it; joints
// in between still count (their rotations are in their children's
// globals). Where two joints of one chain match the same joint of ours
// (CMU's LeftWrist and lhand), the deeper one drives it: its global
// rotation is the segment's.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "sim/bvh/bvh_import.hpp"

namespace demtrack::sim {

struct BvhAutoMap {
  BvhJointMap map;
  /// BVH joints that drive none of ours (legs, head, …), in file order.
  std::vector<std::string> unmapped;
};

BvhAutoMap auto_joint_map(const BvhFile& file);

/// The side a joint name says (by the rules above), if any.
std::optional<skel::Side> bvh_joint_side(std::string_view name);

}  // namespace demtrack::sim
