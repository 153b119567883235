// Frame assembly, the second half of Fuser::frame_at: from the trackers'
// values at the frame time (FrameInputs) to the Frame — local rotations,
// degraded-tracking policy, joint limits, DEM poses and rates, forward
// kinematics. It reads nothing of the tracks, so the two halves can run
// one after the other (Fuser::frame_at) or in two threads (replay as fast
// as possible), with the same bits either way: assembly is a function of
// the inputs and of its own state from earlier frames (held values,
// finger rotations, per-joint memo, the two-axis joints' heading filters),
// taken in frame order.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include "fusion/anatomy.hpp"
#include "fusion/frame.hpp"
#include "fusion/joint_limits.hpp"
#include "fusion/skeleton.hpp"
#include "fusion/two_axis_heading.hpp"

namespace demtrack::fusion {

struct FuserConfig;

/// What the trackers say at one frame time.
struct FrameInputs {
  std::int64_t t_ns = 0;  ///< CLOCK_MONOTONIC ns
  struct Segment {
    Eigen::Quaterniond q = Eigen::Quaterniond::Identity();  ///< segment → W (calibrated)
    Eigen::Vector3d omega = Eigen::Vector3d::Zero();        ///< rad/s, in W
    PoseSource source = PoseSource::invalid;
    bool valid = false;  ///< false: IMU not calibrated or no value at t_ns
  };
  /// One per FuserConfig::imus binding, in binding order.
  std::vector<Segment> imus;
  /// Counts the body calibrations the segments were taken in: a change
  /// means their headings were reset, and the two-axis joints' heading
  /// corrections, learnt in the old ones, are held less certain
  /// (TwoAxisHeading::forget).
  std::uint64_t calibration = 0;
  struct Hand {
    std::optional<anat::HandAngles> now;      ///< glove angles at t_ns
    std::optional<anat::HandAngles> before;   ///< at t_ns − FrameAssembler::kFingerRateStep
    PoseSource source = PoseSource::invalid;  ///< of `now`
  };
  std::array<Hand, 2> hands;  ///< indexed by skel::Side
};

/// The pose a joint with no usable data is reported in (PoseSource::
/// invalid, and what decaying joints blend to): standing in the N-pose
/// (anat::n_pose: arms hanging, palms towards the thighs) with open hands.
/// Local rotations, joint → parent. Outputs that must send something for
/// such a joint send this, so the Agent looks the same in all of them.
std::array<Eigen::Quaterniond, skel::kJointCount> neutral_pose(const skel::Skeleton& skeleton);

class FrameAssembler {
 public:
  /// Span of the finger-rate difference, ns.
  static constexpr std::int64_t kFingerRateStep = 10'000'000;

  FrameAssembler(const FuserConfig& config, const skel::Skeleton& skeleton);

  /// The frame for `in`. Inputs must come in increasing time (the
  /// degradation policy, the finger rates and the two-axis heading filters
  /// use earlier frames).
  const Frame& assemble(const FrameInputs& in);
  /// The last frame assembled.
  const Frame& frame() const { return frame_; }

 private:
  struct Held {  // per joint, for the degradation policy
    Eigen::Quaterniond local = Eigen::Quaterniond::Identity();
    std::int64_t good_ns = 0;
    bool ever = false;
  };
  /// Per joint, the last inputs (local rotation before its limit, relative
  /// rate) of the local-pose step and what it gave: the step is a pure
  /// function of them, so a repeat (rest-pose, held or untracked joints)
  /// reuses the result bit for bit.
  struct LocalMemo {
    Eigen::Quaterniond in_local;
    Eigen::Vector3d in_omega;
    Eigen::Quaterniond local;  ///< after the limit
    bool limited = false;
    bool set = false;
    dem::DualQuat sigma;
    dem::Dem pose;
    dem::Twist twist;
    dem::Dem rates;
  };

  skel::Skeleton skeleton_;
  /// The hips in the world, m: (0, 0, skel::standing_hips_height).
  Eigen::Vector3d hips_position_;
  std::vector<skel::JointIndex> imu_segment_;            ///< per binding
  std::array<int, skel::kJointCount> imu_of_segment_{};  ///< binding index or −1
  std::array<bool, 2> glove_bound_{false, false};
  /// With no IMU on the hips: the lowest tracked trunk segment (spine or
  /// chest) whose rotation the hips and an untracked spine share
  /// (torso_share.hpp); kNoParent when there is none (hips stay at rest).
  skel::JointIndex torso_source_ = skel::kNoParent;
  std::int64_t hold_ns_ = 0;
  std::int64_t decay_ns_ = 0;
  bool joint_limits_ = true;
  std::array<JointLimit, skel::kJointCount> limits_;
  std::array<LimitInterior, skel::kJointCount> limit_interior_{};
  std::array<Eigen::Quaterniond, skel::kJointCount> neutral_{};
  std::array<Held, skel::kJointCount> held_{};
  std::array<LocalMemo, skel::kJointCount> memo_{};
  /// Per two-axis joint (elbow, wrist) whose segment and parent both have
  /// an IMU: its heading filter; and per segment the heading correction
  /// last applied to its IMU (rad about W's up; the parent's included).
  std::array<std::optional<TwoAxisHeading>, skel::kJointCount> two_axis_{};
  std::array<double, skel::kJointCount> heading_applied_{};
  std::uint64_t two_axis_calibration_ = 0;  ///< the calibration they learnt in
  /// Per side, the finger rotations at the frame time and one rate step
  /// earlier (only that side's joints are meaningful), and the angles the
  /// former came from.
  std::array<std::array<Eigen::Quaterniond, skel::kJointCount>, 2> hand_now_{}, hand_before_{};
  std::array<anat::HandAngles, 2> last_now_angles_{};
  std::array<bool, 2> last_now_valid_{false, false};
  Frame frame_;
};

}  // namespace demtrack::fusion
