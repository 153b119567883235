// From our body frame to Unity's, for VMC.
//
// Ours (fusion/skeleton.hpp): right-handed, +x right, +y forward, +z up.
// Unity: left-handed, +x right, +y up, +z forward. The map between them
// is the swap of y and z,
//     p_unity = M p,   M = [1 0 0; 0 0 1; 0 1 0],
// a reflection (det M = −1), which is exactly what turns one handedness
// into the other, so no axis is negated. A rotation R in our frame is
// M R M in Unity's; for a unit quaternion (x, y, z, w) that is
//     q_unity = (−x, −z, −y, w)
// (a reflection keeps the angle's cosine, moves the axis by M and flips
// its sense: axial vectors pick up det M). Both maps are their own
// inverse, so the same functions convert back.
//
// Local rotations. Every joint frame of ours is parallel to the body frame
// in the T-pose (identity local rotations), and so is every bone of a
// normalized Unity humanoid (VRM, and what VMC receivers assume: local
// rotation identity in the T-pose, arms out sideways, palms down, thumbs
// forward). So a bone's Unity localRotation is to_unity(our local
// rotation), one constant M for every bone, and its localPosition is
// to_unity(our local translation), metres.
//
// OpenXR joint frames (+Z back along the bone, +Y out of the back of the
// hand, Skeleton::openxr_axes) do not enter VMC: they are a per-joint
// constant A_j with q_ours(j → parent) = A_parent q_openxr A_j⁻¹, which a
// consumer of OpenXR-convention rotations applies before this conversion.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace demtrack::daemon::vmc {

/// Position (m) in our body frame → Unity (and back: the map is an involution).
inline Eigen::Vector3d to_unity(const Eigen::Vector3d& p) { return {p.x(), p.z(), p.y()}; }

/// Rotation in our frame → the same rotation in Unity's (an involution).
/// Input unit; output unit.
inline Eigen::Quaterniond to_unity(const Eigen::Quaterniond& q) {
  return Eigen::Quaterniond(q.w(), -q.x(), -q.z(), -q.y());
}

}  // namespace demtrack::daemon::vmc
