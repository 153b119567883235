#include "daemon/outputs/vmc/vmc_bones.hpp"

#include <array>

namespace demtrack::daemon::vmc {
namespace {

using skel::BodyJoint;
using skel::HandJoint;
using skel::joint;
using skel::Side;

constexpr BoneMapping body(std::string_view name, BodyJoint j, BodyJoint parent) {
  return {name, joint(j), joint(parent)};
}
constexpr BoneMapping hand(std::string_view name, Side s, HandJoint j, HandJoint parent) {
  return {name, joint(s, j), joint(s, parent)};
}

// The hand bones of one side, in Unity's HumanBodyBones order.
#define DEMTRACK_VMC_HAND(Side_, side_)                                                            \
  BoneMapping{#Side_ "Hand", joint(Side::side_, HandJoint::wrist),                                 \
              joint(BodyJoint::side_##_forearm)},                                                  \
      hand(#Side_ "ThumbProximal", Side::side_, HandJoint::thumb_metacarpal, HandJoint::wrist),    \
      hand(#Side_ "ThumbIntermediate", Side::side_, HandJoint::thumb_proximal,                     \
           HandJoint::thumb_metacarpal),                                                           \
      hand(#Side_ "ThumbDistal", Side::side_, HandJoint::thumb_distal, HandJoint::thumb_proximal), \
      hand(#Side_ "IndexProximal", Side::side_, HandJoint::index_proximal, HandJoint::wrist),      \
      hand(#Side_ "IndexIntermediate", Side::side_, HandJoint::index_intermediate,                 \
           HandJoint::index_proximal),                                                             \
      hand(#Side_ "IndexDistal", Side::side_, HandJoint::index_distal,                             \
           HandJoint::index_intermediate),                                                         \
      hand(#Side_ "MiddleProximal", Side::side_, HandJoint::middle_proximal, HandJoint::wrist),    \
      hand(#Side_ "MiddleIntermediate", Side::side_, HandJoint::middle_intermediate,               \
           HandJoint::middle_proximal),                                                            \
      hand(#Side_ "MiddleDistal", Side::side_, HandJoint::middle_distal,                           \
           HandJoint::middle_intermediate),                                                        \
      hand(#Side_ "RingProximal", Side::side_, HandJoint::ring_proximal, HandJoint::wrist),        \
      hand(#Side_ "RingIntermediate", Side::side_, HandJoint::ring_intermediate,                   \
           HandJoint::ring_proximal),                                                              \
      hand(#Side_ "RingDistal", Side::side_, HandJoint::ring_distal,                               \
           HandJoint::ring_intermediate),                                                          \
      hand(#Side_ "LittleProximal", Side::side_, HandJoint::little_proximal, HandJoint::wrist),    \
      hand(#Side_ "LittleIntermediate", Side::side_, HandJoint::little_intermediate,               \
           HandJoint::little_proximal),                                                            \
      hand(#Side_ "LittleDistal", Side::side_, HandJoint::little_distal,                           \
           HandJoint::little_intermediate)

constexpr std::array<BoneMapping, 41> kPerformer = {
    BoneMapping{"Hips", joint(BodyJoint::hips), skel::kNoParent},
    body("Spine", BodyJoint::spine, BodyJoint::hips),
    body("Chest", BodyJoint::chest, BodyJoint::spine),
    body("LeftShoulder", BodyJoint::left_shoulder, BodyJoint::chest),
    body("LeftUpperArm", BodyJoint::left_upper_arm, BodyJoint::left_shoulder),
    body("LeftLowerArm", BodyJoint::left_forearm, BodyJoint::left_upper_arm),
    body("RightShoulder", BodyJoint::right_shoulder, BodyJoint::chest),
    body("RightUpperArm", BodyJoint::right_upper_arm, BodyJoint::right_shoulder),
    body("RightLowerArm", BodyJoint::right_forearm, BodyJoint::right_upper_arm),
    DEMTRACK_VMC_HAND(Left, left),
    DEMTRACK_VMC_HAND(Right, right),
};

constexpr std::array<BoneMapping, 32> kAssistant = {
    DEMTRACK_VMC_HAND(Left, left),
    DEMTRACK_VMC_HAND(Right, right),
};

#undef DEMTRACK_VMC_HAND

}  // namespace

std::span<const BoneMapping> performer_bones() { return kPerformer; }
std::span<const BoneMapping> assistant_bones() { return kAssistant; }

std::span<const BoneMapping> bones_for(VmcOptions::Mode mode) {
  return mode == VmcOptions::Mode::assistant ? assistant_bones() : performer_bones();
}

const BoneMapping* find_bone(std::string_view unity_name) {
  for (const BoneMapping& b : kPerformer) {
    if (b.unity_name == unity_name) return &b;
  }
  return nullptr;
}

}  // namespace demtrack::daemon::vmc
