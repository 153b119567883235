// BVH export of tracked (or simulated) motion: the arm and hand hierarchy
// of sim/bvh/bvh_skeleton.hpp with the skeleton's rest offsets (our T-pose,
// converted to BVH's Y-up frame), a fixed frame rate (poses resampled:
// slerp of every local rotation, lerp of the hips position between the
// two surrounding input poses), degrees, "Zrotation Xrotation Yrotation"
// (or XYZ) channels, positions in metres scaled by `units_per_metre`.
// Blender imports it as is (File → Import → Motion Capture, Y up).
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <ostream>
#include <span>
#include <string>
#include <vector>

#include "fusion/frame.hpp"
#include "fusion/skeleton.hpp"
#include "sim/motion/motion.hpp"
#include "sim/recording/recording.hpp"

namespace demtrack::sim {

/// One pose of the whole skeleton, as BVH needs it.
struct BvhPose {
  std::int64_t t_ns = 0;
  /// Hips joint frame → world (our Z-up world), rotation and position (m).
  Eigen::Quaterniond hips_rotation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d hips_position = Eigen::Vector3d::Zero();
  /// Joint frame → parent joint frame (identity = rest); the hips entry
  /// is ignored (hips_rotation holds it).
  std::array<Eigen::Quaterniond, skel::kJointCount> local;
  BvhPose() { local.fill(Eigen::Quaterniond::Identity()); }
};

/// From a fused frame: local rotations, hips world pose.
BvhPose bvh_pose(const fusion::Frame& f);
/// From a recorded frame (/frames): joints found by name in `s` (others
/// stay at rest); the hips' DEM pose is its pose in the world (hips at
/// the world origin — recordings made before the frames stood them at
/// standing height — stand at skel::standing_hips_height of `s`). nullopt
/// with `error` when a pose is not finite.
std::optional<BvhPose> bvh_pose(const mcap::FrameRecord& f, const skel::Skeleton& s,
                                std::string& error);
/// From a simulated motion at time t (s); t_ns = t in ns.
BvhPose bvh_pose(const Motion& m, const skel::Skeleton& s, double t);

struct BvhExportOptions {
  double rate_hz = 60;  ///< output frame rate, > 0
  bool xyz = false;     ///< Xrotation Yrotation Zrotation instead of ZXY
  double units_per_metre = 1;
  int decimals = 6;  ///< digits after the point for every number
};

/// Writes a BVH of `poses` (increasing t_ns) resampled at options.rate_hz
/// from the first pose's time to the last. `progress(done, total)` is
/// called now and then (may be empty). False with `error` for no poses,
/// decreasing times, a bad rate or a stream failure.
bool write_bvh(std::ostream& out, const skel::Skeleton& s, std::span<const BvhPose> poses,
               const BvhExportOptions& options, std::string& error,
               const std::function<void(std::size_t, std::size_t)>& progress = {});

/// The pose at time t_ns by interpolating `poses` (clamped to their range).
BvhPose interpolate(std::span<const BvhPose> poses, std::int64_t t_ns);

}  // namespace demtrack::sim
