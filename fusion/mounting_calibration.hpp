// Sensor-to-segment mounting from two or more static poses.
//
// One static pose shows each IMU gravity in one direction only, which
// leaves the sensor's rotation about the vertical on its segment (its
// mounting "yaw") tied to the heading: Fuser::calibrate resolves it with
// the magnetometer heading shared by all 9D IMUs, so every IMU's own
// magnetometer heading error at that pose ends up in its mounting, and
// for 6D IMUs it is not observable at all. A second pose in which the
// segment points another way relative to gravity (N-pose and T-pose: the
// arm segments turn by ~90°) gives a second direction, and two
// non-parallel directions fix the whole rotation (Wahba's problem, solved
// here by the SVD of the attitude profile matrix). The heading of each
// IMU's earth frame relative to the body-aligned world W then follows
// from its measured orientation alone, per IMU, averaged over the poses:
// a constant heading error of an IMU's magnetometer becomes part of its
// heading (a rotation about the earth vertical, which is what such an
// error is) instead of a mounting rotation (which would tilt its axes
// once the segment moves).
//
// Frames: "up" is +z of ENU (track earth frame) and of W; up_sensor is it
// in the sensor frame, up_segment in the segment frame. segment_to_sensor
// maps segment-frame vectors to the sensor frame (BodyCalibration::Imu).
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "fusion/anatomy.hpp"
#include "fusion/fuser.hpp"

namespace demtrack::fusion {

/// One direction seen in both frames (unit vectors).
struct DirectionPair {
  Eigen::Vector3d in_sensor;
  Eigen::Vector3d in_segment;
};

struct MountingFit {
  Eigen::Quaterniond segment_to_sensor = Eigen::Quaterniond::Identity();
  /// rad, the largest angle between two of the segment-frame directions
  /// (folded to ≤ π/2: a direction and its opposite do not help).
  double spread = 0;
  /// rad, the largest angle between segment_to_sensor · in_segment and
  /// in_sensor over the pairs (what one rigid rotation cannot explain).
  double residual = 0;
};

/// The rotation R minimising Σ |in_sensor − R · in_segment|² (equal
/// weights). nullopt with `error` set for fewer than two pairs, a
/// non-finite or zero vector, or directions spreading less than
/// `min_spread_rad` in the segment frame (the rotation about them would be
/// a guess).
std::optional<MountingFit> fit_mounting(const std::vector<DirectionPair>& pairs,
                                        double min_spread_rad, std::string* error);

/// What the calibration saw at one static pose.
struct StaticPoseCapture {
  anat::PostureAngles posture;
  std::int64_t t_ns = 0;
  /// Per FuserConfig::imus entry: the track's orientation (sensor → its
  /// earth frame) at t_ns; nullopt when the track had no data.
  std::vector<std::optional<Eigen::Quaterniond>> sensor_to_earth;
  /// Per entry, for tracks running their own 9D filter: the filter's
  /// heading offset then (rad, OrientationFilter::heading_offset), so the
  /// heading taken at this pose can later follow what the filter learnt
  /// since (rereference_headings); nullopt for other tracks.
  std::vector<std::optional<double>> heading_offset;
};

/// The tracks' orientations at t_ns while the trainee holds `posture`.
StaticPoseCapture capture_static_pose(const Fuser& fuser, const anat::PostureAngles& posture,
                                      std::int64_t t_ns);

struct MultiPoseOptions {
  /// rad: a segment whose up direction (segment frame) turns less than
  /// this between the poses keeps its single-pose calibration (≈ 30°: the
  /// torso stays upright in the N- and T-pose).
  double min_spread_rad = 0.52;
  /// rad: a fit leaving a larger residual (the trainee did not hold the
  /// postures, or the IMU moved on the strap) is rejected.
  double max_residual_rad = 0.26;
  /// rad: IMUs with an earth-referenced heading (9D) see the one facing
  /// direction of the trainee, up to their heading errors (a few degrees).
  /// A refined one further than this from the median of three or more
  /// refined ones saw a transient field at a pose, which its filter
  /// forgets again; it is given the median (0 = never).
  double max_heading_deviation_rad = 0.14;
};

struct MultiPoseImuResult {
  bool refined = false;
  MountingFit fit;
  double heading = 0;   ///< rad, the IMU's new heading (BodyCalibration::Imu::heading)
  std::string why_not;  ///< when not refined
  /// rad: how far the IMU's own heading was from the others' median when
  /// it was replaced by the median (see max_heading_deviation_rad).
  std::optional<double> heading_outlier;
};

/// Refines the fuser's body calibration from `poses` (two or more; the
/// last one is the pose the fuser was calibrated in last). Per IMU with
/// data in every pose and a well-spread, consistent fit: segment_to_sensor
/// from gravity alone, heading the circular mean over the poses of the
/// yaw taking the posture's expected segment orientation to the measured
/// one, unless it is an outlier among the 9D IMUs' (see
/// MultiPoseOptions::max_heading_deviation_rad). Other IMUs are left as
/// they are. Returns one entry per binding.
std::vector<MultiPoseImuResult> refine_mounting(Fuser& fuser,
                                                const std::vector<StaticPoseCapture>& poses,
                                                const MultiPoseOptions& options = {});

}  // namespace demtrack::fusion
