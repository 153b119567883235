// What the fuser produces at every output tick: for every joint of the
// skeleton its DEM pose and DEM velocity, and flags that say how far to
// trust them (Monado-style valid/tracked bits per quantity, plus where the
// value came from).
#pragma once

#include <array>
#include <cstdint>
#include <string_view>

#include "fusion/dem.hpp"
#include "fusion/skeleton.hpp"

namespace demtrack::fusion {

/// Where a joint's value at the frame time came from.
enum class PoseSource : std::uint8_t {
  exact = 0,     ///< a measurement at the frame time
  interpolated,  ///< between two measurements around the frame time
  predicted,     ///< extrapolated from the newest measurement with its twist
  held,          ///< degraded: the last good value, held
  decaying,      ///< degraded: blending from the held value to the neutral pose
  invalid,       ///< no usable data: the neutral pose, flagged invalid
  fixed,         ///< not tracked by design (e.g. no torso IMU): the rest pose
};
std::string_view to_string(PoseSource s);

struct JointFlags {
  bool orientation_valid = false;    ///< rotation is usable
  bool orientation_tracked = false;  ///< rotation came from live data (not held/decayed/fixed)
  bool angular_velocity_valid = false;
  bool linear_velocity_valid = false;
  bool limit_active = false;  ///< a joint limit changed the rotation this frame
  PoseSource source = PoseSource::invalid;
};

struct JointState {
  /// σ_local: joint frame → parent frame (rest offset, m, and rotation).
  dem::DualQuat local;
  /// The DEM of σ_local: rot = rotation vector (rad), lin = e₂ = J_l⁻¹ t (m).
  dem::Dem pose;
  /// Spatial twist of σ_local in the parent frame: ang = angular velocity
  /// of the joint relative to its parent (rad/s), lin = ṫ − ω × t (m/s).
  dem::Twist twist;
  /// DEM parameter rates ė (rad/s, m/s): ė₁ = J_l⁻¹ ω, ė₂ from the twist.
  dem::Dem rates;
  /// σ_world: joint frame → calibrated world frame (body heading along +y,
  /// +z up, right-handed, origin on the floor below the hips joint: the
  /// root is not position-tracked, so the hips stay at (0, 0,
  /// skel::standing_hips_height) of the configured body and only rotate).
  /// The hips' `local` is this same pose (its parent is the world).
  dem::DualQuat world;
  Eigen::Vector3d angular_velocity_world = Eigen::Vector3d::Zero();  ///< rad/s, world frame
  Eigen::Vector3d velocity_world = Eigen::Vector3d::Zero();          ///< m/s of the joint origin
  JointFlags flags;
};

struct Frame {
  std::int64_t t_ns = 0;  ///< the time the frame refers to, CLOCK_MONOTONIC ns
  std::uint64_t seq = 0;  ///< +1 per frame
  std::array<JointState, skel::kJointCount> joints;
};

}  // namespace demtrack::fusion
