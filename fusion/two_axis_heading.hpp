// Relative heading from a two-axis joint. The elbow (flexion, then
// pronation about the forearm) and the wrist (flexion, then deviation)
// turn about one axis fixed in the parent segment and one fixed in the
// child (anat::set_arm): whatever the joint does, the angle between the
// first axis and the second, both seen in the world, stays the same. Two
// IMUs whose heading references disagree by δ (hard-iron residue, a field
// that differs between the upper arm and the forearm, gyro drift in 6D)
// break that; the child's axis turned back by δ about the vertical
// restores it. So the joint measures the child's heading relative to its
// parent — what a joint angle depends on — and no magnetic field disturbs
// that measurement.
//
// How well depends on the pose: with the child's axis vertical (a forearm
// hanging straight down) a turn about the vertical changes nothing and the
// pose says nothing. A Kalman filter weighs each frame by that
// sensitivity. Its state:
//  - δ, the correction (rad about W's up, applied to the child),
//    mean-reverting to 0 over `revert_s` with stationary spread
//    `spread_deg`: each IMU's own heading reference is right on average,
//    so a correction is trusted while the joint keeps confirming it. In 6D
//    the frames confirm a drift far faster than it reverts, so δ follows.
//  - the axes' offset from perpendicular (cos of their angle), a constant
//    of the body: the skeleton's axes are perpendicular, a real elbow's are
//    not quite (its carrying angle). Estimated, not assumed, because an
//    offset taken for δ would turn the forearm by a pose-dependent angle.
//    The two separate because δ's effect scales with the sensitivity,
//    which the pose changes, and the offset's does not; arm poses seldom
//    turn the sensitivity's sign, so this takes more frames than δ alone.
// The violation a frame shows is not white noise — mounting and
// inclination errors change with the pose over a second or so — so each
// frame's variance is noise² × correlation / dt, which also makes the
// filter independent of the frame rate.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>

namespace demtrack::fusion {

struct TwoAxisHeadingParams {
  double spread_deg = 3.0;  ///< stationary 1σ of the relative heading error, deg
  double revert_s = 30.0;   ///< time the correction takes to revert to 0 unconfirmed, s
  /// 1σ of the constraint's violation from other errors, deg. A real
  /// elbow is not quite a hinge: on retargeted motion capture its
  /// violation reaches 4°, and a violation held through a pose is taken
  /// for a heading error. At 1° the punch clip's right forearm got a
  /// 2.5° constant offset even from ideal sensors; at 2° run-mocap's
  /// largest offsets over seeds 1–3 went from 2.96/2.13/2.85° to
  /// 1.58/1.54/1.98° and the arm means from 0.91/0.84/0.99° to
  /// 0.85/0.78/0.91°, while scripted (hinge) sessions lost 0.00–0.04°.
  double noise_deg = 2.0;
  double correlation_s = 1;  ///< that violation's correlation time, s
  /// The violation's 1σ grows by this per rad/s of the joint's relative
  /// angular rate (s: rad of violation per rad/s). While a joint turns
  /// fast the two IMUs' inclinations err differently (each accelerometer
  /// sees motion its chain prediction misses), and a burst of violation
  /// would be held as heading long after the motion. The punch clip's
  /// guard, reached by one fast swing, kept a 1.2–1.4° offset on the right
  /// forearm from ideal sensors with the constraint (0.2–0.3° without).
  /// At 0.01 (on the clip windows before clips were played whole,
  /// sim/motion/clip_motion.hpp): dev clips over seeds 1–3, arm means 0.755/0.763/0.827° →
  /// 0.742/0.759/0.813°, largest offsets 1.31/1.21/1.44° → 1.00/1.21/1.43°,
  /// scripted sessions unchanged; the sum of both rates' squares (not
  /// their difference) cost byebye seed 2 0.17°.
  double rate_noise_s = 0.01;
  /// 1σ of the axes' offset from perpendicular, deg (a real elbow's
  /// carrying angle: estimated, as a constant, alongside δ).
  double axis_offset_deg = 5.0;
  /// Below this sensitivity (|∂ violation / ∂δ|, 0–1) a frame is not used.
  double min_sensitivity = 0.2;
  /// A violation beyond this (deg) is not the heading (a fast motion's
  /// interpolation, a joint outside the model): the frame is not used.
  double max_violation_deg = 15.0;
};

class TwoAxisHeading {
 public:
  /// parent_axis: the first axis in the parent segment's frame; child_axis:
  /// the second in the child segment's frame (nominally perpendicular).
  TwoAxisHeading(const Eigen::Vector3d& parent_axis, const Eigen::Vector3d& child_axis,
                 const TwoAxisHeadingParams& p = {});

  /// One frame at t_ns (CLOCK_MONOTONIC ns, increasing): parent and child
  /// segment → W. `child` already carries the parent's own correction, not
  /// this one. `relative_rate` is |ω_child − ω_parent| (rad/s), which
  /// widens the frame's violation noise (rate_noise_s). Returns the
  /// correction to apply to the child (rad about W's +z):
  /// child_corrected = Rz(correction) · child.
  double update(std::int64_t t_ns, const Eigen::Quaterniond& parent,
                const Eigen::Quaterniond& child, double relative_rate = 0);
  /// The segments' headings were reset (a new body calibration): the
  /// correction keeps its value but its uncertainty returns to the
  /// stationary spread, so the next frames decide it afresh.
  void forget();
  /// The correction without a new frame (a segment not tracked now).
  double correction() const { return x_(0); }
  /// The axes' estimated offset from perpendicular: cos of their angle.
  double axis_offset() const { return x_(1); }
  /// The correction's 1σ, rad.
  double sigma() const;

 private:
  void predict(double dt_s);

  Eigen::Vector3d parent_axis_, child_axis_;
  TwoAxisHeadingParams params_;
  double spread2_ = 0;  // rad²
  double noise2_ = 0;   // rad²
  double max_violation_ = 0;
  Eigen::Vector2d x_ = Eigen::Vector2d::Zero();  // δ (rad), axes' offset cos (−)
  Eigen::Matrix2d p_ = Eigen::Matrix2d::Zero();  // their covariance
  std::int64_t t_ns_ = 0;
  bool started_ = false;
};

}  // namespace demtrack::fusion
