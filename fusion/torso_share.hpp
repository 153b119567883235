// The untracked part of the trunk, from the tracked segment above it.
//
// A station with a chest tracker and none on the pelvis (the standard
// station) measures the chest's world rotation C and nothing below it. The
// hips are the frame's root and the spine sits between them and the chest,
// so without this the whole of C — the trainee's turns on the spot
// included — lands on the chest joint, whose limits (a thoracic joint turns
// and bends some tens of degrees, not a full turn) then clamp it, and the
// arms hang off a wrong chest. What a body does instead:
//  - the hips take C's heading H (its twist about the world vertical): the
//    pelvis turns with the trunk;
//  - the rest, R = H⁻¹·C (the trunk's bend and its twist against the
//    pelvis), is shared equally by the lumbar spine and the chest: each
//    local rotation is R^½, so neither takes a bend the two make together.
// Angular velocities follow the same split: the hips the vertical part of
// the chest's world rate, the spine half of the rest (in the hips' frame).
// Frames: world = W (z up); locals map a joint's frame into its parent's.
#pragma once

#include <Eigen/Geometry>

namespace demtrack::fusion {

struct TorsoShare {
  Eigen::Quaterniond hips_local = Eigen::Quaterniond::Identity();   ///< hips → W
  Eigen::Vector3d hips_omega = Eigen::Vector3d::Zero();             ///< rad/s, in W
  Eigen::Quaterniond spine_local = Eigen::Quaterniond::Identity();  ///< spine → hips
  Eigen::Vector3d spine_omega = Eigen::Vector3d::Zero();  ///< rad/s, relative, in the hips' frame
};

/// The share for a chest at `chest_world` (chest → W, unit) turning at
/// `chest_omega` (rad/s, in W). `spine_untracked`: false when the spine
/// has a tracker of its own (then only the heading goes to the hips and
/// the spine's local is left to it: spine_local stays identity).
TorsoShare share_torso(const Eigen::Quaterniond& chest_world, const Eigen::Vector3d& chest_omega,
                       bool spine_untracked);

}  // namespace demtrack::fusion
