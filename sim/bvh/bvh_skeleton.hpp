// What BVH export and import share: the frame conversion between our
// Z-up body/world frame and BVH's Y-up one, Euler angle conversions for
// BVH rotation channels, and the arm-and-hand hierarchy we write.
//
// Frames. Ours (fusion/skeleton.hpp): +x right, +y forward, +z up. BVH
// (as Blender and MotionBuilder read it): +Y up, +Z the character's
// forward, +X the character's left — right-handed, so the conversion is a
// proper rotation: X = −x, Y = z, Z = y (v_bvh = kToBvh · v_ours), and a
// rotation R_ours becomes kToBvh · R_ours · kToBvhᵀ.
//
// Euler channels: a joint's rotation is the product of its rotation
// channels in the order they are listed (intrinsic), e.g. "Zrotation
// Xrotation Yrotation" means R = Rz(z) · Rx(x) · Ry(y); angles in degrees
// in the file, rad in this API.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <string>
#include <vector>

#include "fusion/skeleton.hpp"

namespace demtrack::sim::bvh {

/// v_bvh = to_bvh() · v_ours.
const Eigen::Matrix3d& to_bvh();
Eigen::Vector3d to_bvh(const Eigen::Vector3d& v_ours);
Eigen::Vector3d from_bvh(const Eigen::Vector3d& v_bvh);
Eigen::Quaterniond to_bvh(const Eigen::Quaterniond& q_ours);
Eigen::Quaterniond from_bvh(const Eigen::Quaterniond& q_bvh);

/// A rotation channel's axis (0 = X, 1 = Y, 2 = Z).
using EulerOrder = std::array<int, 3>;
inline constexpr EulerOrder kZXY = {2, 0, 1};

/// R = R_axis0(a[0]) · R_axis1(a[1]) · R_axis2(a[2]), angles in rad.
Eigen::Quaterniond from_euler(const EulerOrder& order, const Eigen::Vector3d& angles);
/// Angles (rad) in `order` with from_euler(order, angles) = q; the middle
/// angle in [−π/2, π/2]. Where the solution is not unique (gimbal lock,
/// or the ±2π turns), the one nearest `previous` (rad, per angle) is
/// chosen, so a joint's curves stay continuous frame to frame.
Eigen::Vector3d to_euler(const EulerOrder& order, const Eigen::Quaterniond& q,
                         const Eigen::Vector3d& previous = Eigen::Vector3d::Zero());

/// One joint of the hierarchy we export.
struct ExportJoint {
  skel::JointIndex joint = 0;
  int parent = -1;  ///< index into the export list; −1 for the root (hips)
  /// Offset from the parent in the parent's frame at rest, BVH frame, m.
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  /// End Site offset (BVH frame, m) for joints without exported children:
  /// the tip joint's rest offset, or the bone along bone_axis.
  bool end_site = false;
  Eigen::Vector3d end_offset = Eigen::Vector3d::Zero();
};

/// Hips, spine, chest, both arms and both hands. Tips become End Sites of
/// the distal joints; the palm (a fixed child of the wrist) is left out.
/// Parents come before children.
std::vector<ExportJoint> export_hierarchy(const skel::Skeleton& s);

}  // namespace demtrack::sim::bvh
