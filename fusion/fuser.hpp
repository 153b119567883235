// The fuser: samples from every device in, one Frame per output tick out —
// for every joint its DEM pose, DEM velocity and trust flags.
//
// Pipeline per tick (frame time t, host CLOCK_MONOTONIC ns):
//  1. each IMU track is sampled at t (exact / interpolated / predicted);
//  2. calibrated segment orientations in the body-aligned world frame W
//     (+y the trainee's calibrated forward, +z up, origin at the hips):
//        q_W,seg = Rz(−ψ) · q_E,sensor · q_sensor,seg
//     where q_sensor,seg (segment → sensor) and the heading ψ come from a
//     static-pose calibration (calibrate());
//  3. local rotations q_parent⁻¹ q_child, finger rotations from the gloves
//     (GloveCalibration), rest pose for joints no device tracks;
//  4. soft joint limits (cones and twist ranges on the exponential map);
//  5. angular velocities from the gyros (relative rate of child and parent,
//     in the parent frame), finger angles and rates from each glove's
//     reports through a model of its dynamics (glove_rate_filter.hpp); linear velocities by forward
//     kinematics with dual quaternions; DEM poses and parameter rates (ė₁ = J_l⁻¹ ω, ...).
//
// Degraded tracking, per joint (DegradePolicy): a joint whose device has
// no data for the frame time holds its last good local rotation for
// hold_ns, then decays to the neutral pose over decay_ns, then is invalid
// (neutral pose, invalid flags). A missing or faulty device never yields
// NaN and never holds back the other devices.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "fusion/anatomy.hpp"
#include "fusion/frame.hpp"
#include "fusion/frame_assembler.hpp"
#include "fusion/glove_calibration.hpp"
#include "fusion/glove_rate_filter.hpp"
#include "fusion/imu_track.hpp"
#include "fusion/joint_limits.hpp"
#include "fusion/samples.hpp"
#include "fusion/segment_acceleration.hpp"
#include "fusion/skeleton.hpp"
#include "fusion/two_axis_heading.hpp"

namespace demtrack::fusion {

/// Which IMU drives which segment.
struct ImuBinding {
  std::string device_id;
  std::uint8_t sensor = 0;
  skel::JointIndex segment = 0;
  /// Nominal mounting from the device profile (sensor-frame vectors →
  /// segment frame); used only for the heading reset, the calibration
  /// measures the real mounting.
  Eigen::Quaterniond nominal_sensor_to_segment = Eigen::Quaterniond::Identity();
  ImuTrackOptions track;
};

struct GloveBinding {
  std::string device_id;
  skel::Side side = skel::Side::right;
};

struct DegradePolicy {
  std::int64_t hold_ns = 250'000'000;     ///< hold the last good value this long
  std::int64_t decay_ns = 1'000'000'000;  ///< then blend to neutral over this long; invalid after
};

struct FuserConfig {
  skel::BodyMeasurements body;
  std::vector<ImuBinding> imus;
  std::vector<GloveBinding> gloves;
  DegradePolicy degrade;
  bool joint_limits = true;
  /// The elbows' and wrists' two axes correct the forearm's and the hand's
  /// heading relative to their parent segment (TwoAxisHeading), where both
  /// segments have an IMU.
  bool joint_heading_constraints = true;
  TwoAxisHeadingParams joint_heading;
  /// Subtract from each IMU's accelerometer the acceleration the body's
  /// rotations explain (SegmentAcceleration) before its orientation
  /// filter; `sensor_lever_fraction`: where the sensors sit along their
  /// bones, from the joint.
  bool segment_acceleration = true;
  double sensor_lever_fraction = 0.5;
  std::int64_t glove_max_prediction_ns = 50'000'000;
  /// The gloves' angle and rate filter (glove_rate_filter.hpp).
  GloveRateFilterParams glove_filter;
  /// 1σ noise of a glove's normalized reading (fraction of full scale),
  /// carried through the calibration's local gain into each angle's noise
  /// for the rate filter (GloveCalibration::angle_noise); 0: the filter's
  /// fixed angle_noise alone.
  double glove_sensor_noise = 0.002;
};

/// The result of a static-pose calibration, per IMU binding.
struct BodyCalibration {
  struct Imu {
    Eigen::Quaterniond segment_to_sensor = Eigen::Quaterniond::Identity();
    double heading = 0;  ///< rad, the sensor earth frame's yaw relative to W
    bool calibrated = false;
  };
  std::vector<Imu> imus;  ///< one per FuserConfig::imus entry
};

struct FuserCounters {
  std::uint64_t imu_samples = 0;
  std::uint64_t glove_samples = 0;
  std::uint64_t unbound_samples = 0;   ///< from devices no binding names
  std::uint64_t rejected_samples = 0;  ///< non-finite or out-of-order values
  std::uint64_t frames = 0;
};

class Fuser {
 public:
  /// Precondition: skel::validate(config.body) is empty.
  explicit Fuser(FuserConfig config);

  void push(const ImuSample& s);
  void push(const GloveSample& s);

  /// Static-pose calibration at host time t_ns: the trainee holds
  /// `posture` facing their forward. IMUs in 9D share one heading (the
  /// circular mean over all); 6D IMUs each get their own. Returns a
  /// message naming the IMUs that had no data, if any (the others are
  /// calibrated regardless).
  std::optional<std::string> calibrate(const anat::PostureAngles& posture, std::int64_t t_ns);
  const BodyCalibration& body_calibration() const { return calibration_; }
  void set_body_calibration(const BodyCalibration& c);

  GloveCalibration& glove_calibration(skel::Side side) {
    return gloves_[static_cast<std::size_t>(side)].calibration;
  }
  /// The newest glove sample of a side (for capturing calibration poses).
  std::optional<GloveSample> latest_glove(skel::Side side) const;

  /// The frame at host time t_ns: sample(t_ns) then assembler().assemble.
  /// Frames should be asked for in increasing time (velocities of the
  /// fingers and the degradation policy use the previous frame).
  const Frame& frame_at(std::int64_t t_ns);
  /// The first half of frame_at: the trackers' values at t_ns into `out`
  /// (counted as a frame). Reads the tracks and calibration, never the
  /// assembler, so assembler().assemble(out) may run on another thread
  /// while samples keep coming in here — as long as frame_at is not
  /// called meanwhile.
  void sample(std::int64_t t_ns, FrameInputs& out);
  /// The second half of frame_at.
  FrameAssembler& assembler() { return assembler_; }

  const skel::Skeleton& skeleton() const { return skeleton_; }
  const FuserConfig& config() const { return config_; }
  const FuserCounters& counters() const { return counters_; }
  const ImuTrack& imu_track(std::size_t binding) const { return *imus_[binding]; }
  /// For calibration steps that act on a track (magnetometer hard iron).
  ImuTrack& imu_track(std::size_t binding) { return *imus_[binding]; }

 private:
  struct GloveTrack {
    GloveCalibration calibration;
    /// The mapping `history` was filtered with: when `calibration`
    /// changes (a fit at the end of a calibration step, a file loaded),
    /// the kept samples are filtered again with the new one, so the
    /// rates do not see the mapping's step as motion.
    GloveCalibration filtered_with;
    GloveRateFilter filter;
    std::deque<GloveSample> samples;  // the newest raw samples (latest_glove: the last), host ns
    std::deque<GloveState> history;   // filtered, host ns
    bool bound = false;
  };
  void refilter(GloveTrack& g) const;
  /// One raw sample through g's calibration and rate filter into its history.
  void filter_sample(GloveTrack& g, const GloveSample& s) const;
  std::optional<std::size_t> imu_binding(const std::string& device, std::uint8_t sensor) const;
  /// What the body's rotations explain of binding b's accelerometer
  /// sample at t_ns (host timeline) with bias-corrected rate `rate`
  /// (ImuTrack::ExplainAccel).
  Eigen::Vector3d explained_accel(std::size_t b, std::int64_t t_ns, const Eigen::Vector3d& rate);
  std::optional<GloveState> glove_at(const GloveTrack& g, std::int64_t t_ns,
                                     PoseSource* source) const;

  FuserConfig config_;
  skel::Skeleton skeleton_;
  std::vector<std::unique_ptr<ImuTrack>> imus_;
  SegmentAcceleration segment_accel_;
  std::array<GloveTrack, 2> gloves_;
  BodyCalibration calibration_;
  std::uint64_t calibration_count_ = 0;  ///< calibrate() and set_body_calibration() calls
  FrameAssembler assembler_;
  FrameInputs inputs_;  ///< frame_at's scratch
  FuserCounters counters_;
};

}  // namespace demtrack::fusion
