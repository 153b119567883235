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
// parse_joint_map reads "bvh_name = skeleton_joint" lines, '#' comments,
// auto_joint_map in bvh_joint_names.hpp finds one from the names) says
// which BVH joint drives which of our joints. BVH's Y-up frame (a Z-up
// file turned into it first, bvh_up_axis.hpp) is converted to ours
// (sim/bvh/bvh_skeleton.hpp).
//
// Retargeting by rest-pose alignment. A BVH's rest pose has every channel
// zero, so every joint's global rotation is identity there and its bones
// lie along the OFFSETs — a T-pose, arms down, or bones laid along each
// joint's local X (Bandai), whatever the exporter chose. Joint j's motion
// is its BVH joint's global rotation G_j(t) (the product along the BVH
// chain, so unmapped BVH joints in between still count): the actor's
// rotation away from its rest. Our joint's world rotation is
//   W_j(t) = G_j(t) · C_j,
// where C_j is the constant rotation taking our rest segment onto the
// actor's: the rest direction from the joint to the next mapped joint of
// our chain (hips → spine → chest → shoulders' midpoint, shoulder → upper
// arm → forearm → wrist → middle finger, finger joint → next), the same
// pair of joints in both skeletons, or our bone axis against the BVH
// joint's own bone (its children's offsets, End Site) where that next
// joint is not mapped. The roll about the segment: for the hips and the
// chest the rest spread of the legs / the shoulders (left − right, the
// neighbouring bones), elsewhere the body's forward (our +y; the
// actor's the way its standing rest faces, BVH +Z for most exporters,
// −Z for some) where the segments are well away from it, else the
// shortest arc; a joint without a bone (a zero End Site) the segment
// above's. What
// the rest geometry cannot tell (an exporter's right-side frames turned
// half a turn from the left's, a lumbar segment without side branches) the
// motion settles in quarter turns: each arm rolls so the elbow flexes
// towards our flexion side, the spine so its mean twist against the hips
// is nearest zero. So W_j(t) points our segment where the actor's points
// at t, the clip's rest pose gives the actor's rest posture, and a clip
// with our rest (our own exports, to their printed digits) gets C_j = I.
// Unmapped joints of ours keep their rest pose relative to their parent.
// Pronation is the forearm's: where a skeleton's elbow is a hinge and its
// hand joint carries the forearm's axial turn (Bandai, CMU), each frame
// moves the wrist's twist about the forearm's bone onto the forearm, so
// our wrist only flexes and deviates (anat::set_arm's joint model) and
// the hands' world rotations stay the actor's.
//
// Position: the hips' world position is its BVH joint's global position
// times metres_per_unit; when that is not given, the clip's median hips
// height is scaled to ours (the configured body's height × 0.95/1.75,
// the standing trainee's), which also sizes the motion to the body.
//
// Time: a C² natural cubic spline through the frames (sim/motion/
// spline.hpp) of every joint's local rotation (rotation-vector
// coordinates relative to frame 0), the hips' rotation and position, so
// simulated IMUs see no spikes at the clip's frame boundaries.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "fusion/skeleton.hpp"
#include "sim/motion/motion.hpp"
#include "sim/motion/spline.hpp"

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

/// Frame k's global rotation (joint frame → BVH world) and position
/// (BVH frame, file units) of every joint: the product of the rotation
/// channels along the chain; position channels replace a joint's OFFSET.
/// `to_y_up` turns the file's axes into the Y-up frame (bvh_up_axis.hpp):
/// every rotation conjugated, every position turned, so the rest pose's
/// rotations stay identity.
void bvh_globals(const BvhFile& file, std::size_t k, std::vector<Eigen::Quaterniond>& rotation,
                 std::vector<Eigen::Vector3d>& position,
                 const Eigen::Quaterniond& to_y_up = Eigen::Quaterniond::Identity());

/// BVH joint name → skeleton joint.
using BvhJointMap = std::map<std::string, skel::JointIndex>;

/// Reads "bvh_name = skeleton_joint" lines; errors name the line (unknown
/// skeleton joint, a BVH name given twice, syntax).
std::optional<BvhJointMap> parse_joint_map(std::string_view text, BvhError& error);
/// Every BVH joint whose name is a skeleton joint name maps to it (what
/// our own exports need).
BvhJointMap identity_joint_map(const BvhFile& file);

struct BvhImportOptions {
  /// Metres per file unit (0.01 for files in cm); nullopt: the clip's
  /// median hips height becomes the configured body's.
  std::optional<double> metres_per_unit = 1.0;
  /// Moves the clip on the floor so its hips start above the origin
  /// (where the simulated trainee stands); the height is kept.
  bool start_at_origin = false;
  std::string name = "bvh";
  /// The file's up axis ("y", "z", "+z", "-y"…; bvh_up_axis.hpp);
  /// nullopt: found from the motion (the spine's mean direction).
  std::optional<std::string> up_axis;
};

class BvhMotion final : public Motion {
 public:
  /// nullptr with `error` when the map names a BVH joint the file lacks,
  /// two BVH joints drive one of ours, no joint maps to the hips, the file
  /// has no frames, or a position or rotation is out of range.
  static std::unique_ptr<BvhMotion> create(const BvhFile& file, const BvhJointMap& map,
                                           const skel::Skeleton& s, const BvhImportOptions& options,
                                           std::string& error);

  std::string_view name() const override { return name_; }
  double duration() const override;
  /// The spline at t (s), clamped to the clip.
  BodyPose pose(const skel::Skeleton& s, double t) const override;
  /// Root position, heading and the finger flexions (anat::flexion_of of
  /// each finger joint's rotation); spread, thumb abduction, arm and spine
  /// angles are left 0 (glove models need the hands only).
  BodyAngles angles(double t) const override;

  std::size_t frames() const { return frames_; }
  double frame_time() const { return frame_time_; }  ///< s
  /// Frame k's local rotation of joint j (joint frame → parent frame;
  /// identity for unmapped joints).
  Eigen::Quaterniond local(std::size_t k, skel::JointIndex j) const;
  /// The scale used (given, or from the hips height), m per file unit.
  double metres_per_unit() const { return metres_per_unit_; }
  /// The file's up axis used ("+Y", "+Z", …), given or found.
  const std::string& up_axis() const { return up_axis_; }
  /// Whether any finger joint of that side ([left, right]) is mapped.
  const std::array<bool, 2>& drives_fingers() const { return fingers_; }
  /// C_j of the rest-pose alignment (our rest frame → the actor's rest
  /// frame, both our world axes); identity for unmapped joints.
  const Eigen::Quaterniond& rest_alignment(skel::JointIndex j) const { return align_[j]; }

 private:
  BvhMotion() = default;
  // The spline at t: dims 0–2 hips position (world, m), 3–5 the hips'
  // world rotation, then 3 per moving joint (local rotation), each
  // rotation relative to its frame-0 value.
  void evaluate(double t, Eigen::Vector3d& hips_position, Eigen::Quaterniond& hips_rotation,
                std::array<Eigen::Quaterniond, skel::kJointCount>& local) const;

  std::string name_;
  double frame_time_ = 0;
  std::size_t frames_ = 0;
  double metres_per_unit_ = 1;
  std::string up_axis_ = "+Y";
  skel::Skeleton skeleton_;
  std::array<bool, 2> fingers_{};
  std::array<Eigen::Quaterniond, skel::kJointCount> align_;
  Eigen::Quaterniond hips_ref_;
  std::vector<skel::JointIndex> moving_;                   // joints with a spline, in order
  std::array<Eigen::Quaterniond, skel::kJointCount> ref_;  // frame-0 local rotations
  CubicSpline spline_;
};

}  // namespace demtrack::sim
