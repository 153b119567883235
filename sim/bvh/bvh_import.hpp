// BVH import: a motion-capture file as ground-truth motion (sim::Motion)
// for the simulated trainee and the accuracy tests.
//
// Parsing (parse_bvh): HIERARCHY (ROOT/JOINT/End Site, OFFSET, CHANNELS
// with any order of X/Y/Z position and rotation channels) and MOTION
// (Frames, Frame Time, the values). Hostile text never crashes: every
// number must be finite, counts are capped (BvhLimits) before anything is
// allocated, nesting depth is bounded, and each error names the line.
//
// Mapping (BvhMotion): a joint map (BVH joint name → skeleton joint name;
// parse_joint_map reads "bvh_name = skeleton_joint" lines, '#' comments)
// says which BVH joint drives which of our joints. Our joint's world
// rotation is its BVH joint's global rotation (the product along the BVH
// chain, so unmapped BVH joints in between still count), converted from
// BVH's Y-up frame (sim/bvh/bvh_skeleton.hpp); unmapped joints of ours keep
// their rest pose relative to their parent. The BVH's rest pose must be a
// T-pose like ours (arms out sideways, palms down, fingers straight) —
// what our exporter writes; rest-pose retargeting is not done. The hips'
// world position comes from its BVH joint's global position.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "fusion/skeleton.hpp"
#include "sim/motion/motion.hpp"

namespace demtrack::sim {

enum class BvhChannel : std::uint8_t {
  x_position = 0,
  y_position,
  z_position,
  x_rotation,
  y_rotation,
  z_rotation
};

struct BvhJoint {
  std::string name;
  int parent = -1;  ///< index into BvhFile::joints; −1 for a root
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  ///< file units, BVH frame
  std::vector<BvhChannel> channels;
  std::size_t first_channel = 0;  ///< index of its first value in a frame
  bool has_end_site = false;
  Eigen::Vector3d end_offset = Eigen::Vector3d::Zero();
  int line = 0;  ///< where it is declared (1-based)
};

struct BvhFile {
  std::vector<BvhJoint> joints;  ///< declaration order (parents first)
  std::size_t channel_count = 0;
  std::size_t frames = 0;
  double frame_time = 0;       ///< s, > 0
  std::vector<double> values;  ///< frames × channel_count, degrees and file units
  double value(std::size_t frame, std::size_t channel) const {
    return values[frame * channel_count + channel];
  }
  /// Index of the joint named `name`, or −1.
  int find(std::string_view name) const;
};

struct BvhLimits {
  std::size_t max_joints = 4096;
  std::size_t max_depth = 256;
  std::size_t max_values = 64ULL << 20;  ///< frames × channels
};

struct BvhError {
  int line = 0;  ///< 1-based; 0 for the whole file
  std::string message;
  std::string to_string() const;  ///< "line N: message"
};

std::optional<BvhFile> parse_bvh(std::string_view text, BvhError& error,
                                 const BvhLimits& limits = {});

/// BVH joint name → skeleton joint.
using BvhJointMap = std::map<std::string, skel::JointIndex>;

/// Reads "bvh_name = skeleton_joint" lines; errors name the line (unknown
/// skeleton joint, a BVH name given twice, syntax).
std::optional<BvhJointMap> parse_joint_map(std::string_view text, BvhError& error);
/// Every BVH joint whose name is a skeleton joint name maps to it (what
/// our own exports need).
BvhJointMap identity_joint_map(const BvhFile& file);

struct BvhImportOptions {
  double metres_per_unit = 1;  ///< 0.01 for files in cm
  std::string name = "bvh";
};

class BvhMotion final : public Motion {
 public:
  /// nullopt-like: nullptr with `error` when the map names a BVH joint the
  /// file lacks, no joint maps to the hips, or the file has no frames.
  static std::unique_ptr<BvhMotion> create(const BvhFile& file, const BvhJointMap& map,
                                           const skel::Skeleton& s, const BvhImportOptions& options,
                                           std::string& error);

  std::string_view name() const override { return name_; }
  double duration() const override;
  /// Interpolated between the two surrounding frames (slerp / lerp).
  BodyPose pose(const skel::Skeleton& s, double t) const override;
  /// Root position, heading and the finger flexions (anat::flexion_of of
  /// each finger joint's rotation); spread, thumb abduction, arm and spine
  /// angles are left 0 (glove models need the hands only).
  BodyAngles angles(double t) const override;

  std::size_t frames() const { return hips_.size(); }
  double frame_time() const { return frame_time_; }
  /// Frame k's local rotation of joint j (identity for unmapped joints).
  const Eigen::Quaterniond& local(std::size_t k, skel::JointIndex j) const { return local_[k][j]; }

 private:
  BvhMotion() = default;
  struct Hips {
    Eigen::Quaterniond rotation;
    Eigen::Vector3d position;
  };
  void at(double t, std::size_t& k, double& w) const;

  std::string name_;
  double frame_time_ = 0;
  skel::Skeleton skeleton_;
  std::vector<Hips> hips_;
  std::vector<std::array<Eigen::Quaterniond, skel::kJointCount>> local_;
};

}  // namespace demtrack::sim
