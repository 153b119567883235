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
#include <sstream>
#include <string>
#include <vector>

#include "fusion/frame.hpp"
#include "fusion/skeleton.hpp"
#include "sim/bvh/bvh_skeleton.hpp"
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

/// write_bvh for poses that arrive one at a time (a recording streamed):
/// the same text, holding two poses instead of all. begin() takes the
/// first and last poses' times (they fix the frame count the header
/// states), add() the poses in increasing time (each writes the frames
/// due before it), finish() the frames at or after the last pose.
class BvhWriter {
 public:
  BvhWriter(std::ostream& out, const skel::Skeleton& s, const BvhExportOptions& options,
            std::function<void(std::size_t done, std::size_t total)> progress = {});
  /// Writes the hierarchy and the MOTION header. False with `error` for a
  /// bad rate or scale, or last_ns < first_ns.
  bool begin(std::int64_t first_ns, std::int64_t last_ns, std::string& error);
  /// False with `error` when `p` goes back in time or the stream failed.
  bool add(const BvhPose& p, std::string& error);
  bool finish(std::string& error);
  std::size_t frames() const { return frames_; }  ///< BVH frames the header states
  std::size_t written() const { return written_; }

 private:
  std::int64_t frame_time(std::size_t k) const;
  void write_frame(const BvhPose& p);

  std::ostream& out_;
  const skel::Skeleton& s_;
  BvhExportOptions o_;
  std::function<void(std::size_t, std::size_t)> progress_;
  std::vector<bvh::ExportJoint> joints_;
  std::vector<std::size_t> motion_order_;  ///< the order channels appear in
  std::vector<Eigen::Vector3d> previous_;  ///< each joint's last Euler angles (continuity)
  bvh::EulerOrder order_{};
  int decimals_ = 6;
  double period_ns_ = 0;
  std::int64_t t0_ = 0;
  std::size_t frames_ = 0;
  std::size_t written_ = 0;
  std::size_t report_every_ = 1;
  bool have_last_ = false;
  BvhPose last_;
  std::ostringstream text_;
};

}  // namespace demtrack::sim
