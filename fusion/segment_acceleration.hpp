// The part of each body-worn IMU's accelerometer reading that the body's
// rotations explain, predicted from the gyros along the kinematic chain,
// so the orientation filter sees gravity plus only what the chain cannot
// explain.
//
// An accelerometer on a forearm measures gravity plus the acceleration of
// its own point. That point is carried by every segment above it: the
// elbow moves on a circle about the shoulder as the upper arm turns, the
// sensor on a circle about the elbow as the forearm turns. With the
// segments' rates ω (and their derivatives α) and the bones between the
// joints, the acceleration of each joint follows joint by joint:
//   a_joint(child) = a_joint(parent) + α_p × r + ω_p × (ω_p × r)
// (r: parent joint → child joint, world frame), and at the sensor, which
// sits at p from its own joint,
//   a_sensor = a_joint + α × p + ω × (ω × p).
// The orientation filter averages the accelerometer in an almost-inertial
// frame over seconds (tau_acc) to find gravity; what is left of the
// linear acceleration after that averaging tilts it. On the mocap dev
// clips (three seeds) this prediction takes 0.02–0.09° off the arms' mean
// error and a fifth to a quarter off the largest constant offset of any
// clip (bench/README.md, run-mocap).
//
// The segments without an IMU (the collarbones) are taken as rigid with
// the nearest ancestor that has one; the root of the chain is taken as not
// accelerating (its own rotation is still counted). Where the sensor sits
// along its bone is not measured: `lever_fraction` of the bone from its
// joint, the middle by default. An error in it (or in the mounting's
// rotation) makes an error that is the acceleration of a point rigidly
// fixed to the segment, which averages out as that point's velocity stays
// bounded. Mostly: with the simulated sensors halfway, a lever of 0.3 or
// 0.7 of the bone scored within 0.02° of 0.5 on the dev clips, but one of
// 0.8 took 0.01–0.07° onto the arms' mean (seeds 1–3) and the punch
// clip's largest offset from 1.31° to 1.72° (seed 1). Telling it 0.8 for
// sensors that do sit at 0.8 scored worse than leaving 0.5 (0.83/0.78/
// 0.90° against 0.77/0.77/0.83°), probably because the prediction's own
// errors (a gyro scale error in the centripetal term) grow with the
// lever; so where a strap sits is not a setting.
//
// Frames: rates rad/s in the sensor frame; orientations map sensor → W
// (the calibrated world frame, +z up); accelerations m/s². Time ns on the
// host timeline (CLOCK_MONOTONIC).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "fusion/skeleton.hpp"

namespace demtrack::fusion {

class SegmentAcceleration {
 public:
  /// `segments[i]`: the segment IMU binding i is on. lever_fraction: where
  /// each sensor sits along its bone, from its joint (0..1).
  SegmentAcceleration(const skel::Skeleton& skeleton, std::span<const skel::JointIndex> segments,
                      double lever_fraction = 0.5);

  /// Binding i's sample at t_ns with the bias-corrected rate `rate`
  /// (rad/s, sensor frame). segment_to_sensor: the mounting (segment-frame
  /// vectors → sensor frame). sensor_to_w: the sensor's orientation in W,
  /// or nullopt before the body calibration (then only the sensor's own
  /// rotation about its joint is predicted, and its children get no chain
  /// from it). Returns the predicted acceleration of the sensor's point,
  /// sensor frame, m/s² (gravity not included): subtract it from the
  /// accelerometer. Zero for a rate that is not finite, for the first
  /// sample and beyond kMaxPrediction. Call in time order per binding.
  Eigen::Vector3d predict(std::size_t i, std::int64_t t_ns, const Eigen::Vector3d& rate,
                          const Eigen::Quaterniond& segment_to_sensor,
                          const std::optional<Eigen::Quaterniond>& sensor_to_w);

  /// A parent's state older than this is not used for its children (a
  /// device that stopped): their joint is taken as not accelerating.
  static constexpr std::int64_t kMaxParentAgeNs = 50'000'000;
  /// A prediction larger than this (m/s², 16 g, the full scale of the
  /// IMUs trackers use) is a glitch in the rates, not the body's motion:
  /// nothing is subtracted. (A vigorous wave reaches 9 g at the hand.)
  static constexpr double kMaxPrediction = 16.0 * 9.80665;
  /// Rate samples further apart than this give no angular acceleration.
  static constexpr std::int64_t kMaxRateStepNs = 50'000'000;

 private:
  struct Link {
    Eigen::Vector3d lever;                // joint → sensor, segment frame, m
    std::optional<std::size_t> ancestor;  // the nearest binding up the chain
    Eigen::Vector3d from_ancestor;        // ancestor's joint → this joint, its frame at rest, m
  };
  struct State {
    std::int64_t t_ns = 0;
    int rates = 0;  // rate samples seen in sequence (0, 1, 2+)
    // The last two rates, newest first, sensor frame.
    Eigen::Vector3d rate[2] = {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
    bool chained = false;                                   // the world-frame values below are set
    Eigen::Vector3d joint_accel = Eigen::Vector3d::Zero();  // this joint's acceleration, W, m/s²
    Eigen::Vector3d omega_w = Eigen::Vector3d::Zero();      // rad/s, W
    Eigen::Vector3d alpha_w = Eigen::Vector3d::Zero();      // rad/s², W
    Eigen::Quaterniond segment_to_w = Eigen::Quaterniond::Identity();
  };
  // Pushes `rate` into s; the angular acceleration (rad/s², sensor frame)
  // at t_ns, or nullopt when there is no earlier rate in sequence.
  std::optional<Eigen::Vector3d> angular_acceleration(State& s, std::int64_t t_ns,
                                                      const Eigen::Vector3d& rate);
  Eigen::Vector3d joint_acceleration(const Link& l, std::int64_t t_ns) const;

  std::vector<Link> links_;
  std::vector<State> states_;
};

}  // namespace demtrack::fusion
