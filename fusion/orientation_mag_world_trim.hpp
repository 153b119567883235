// Which magnetometer readings of a hard-iron calibration agree with one
// earth field, judged in the world frame.
//
// A sphere fit sees only each reading's distance from the centre. A
// transient field (a tool brought near for a few seconds) that moves the
// readings along the sphere, or pulls a fifth of them off it together,
// leaves a sphere that fits them all but a centre several µT off. With
// the orientation of every reading from the gyroscope and accelerometer
// alone (the 6D orientation: no magnetometer in it, its heading drifting
// only with the gyro's bias), the readings say more: turned into the
// world, every undisturbed reading is the same vector,
//   q_i W (m_i − b) = B₀ + τ_i Ḃ,
// with W = I + E the soft-iron correction (trace E = 0: the scale stays
// the readings'), B₀ the field, and Ḃ a slow turn of the 6D heading over
// the calibration (τ_i ∈ [−½, ½] the reading's place in the sequence);
// linear in (E, W b, B₀, Ḃ). A transient field is a deviation from it in
// one direction for seconds, whatever the orientations.
//
// Solved robustly: the least median of residuals over solutions through
// six readings, then least squares over the readings it explains (twice).
// On the simulated trainees the median residual is the sensor noise; tilt
// errors in fast motion are covered by the limit's floor.
//
// Units: whatever the readings use. Frames: m_i sensor; q_i maps sensor
// to the 6D world (z up, heading arbitrary).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <optional>
#include <vector>

namespace demtrack::fusion {

struct MagWorldTrimOptions {
  std::size_t trials = 200;  ///< six-reading solutions tried (fixed-seed draws)
  /// A reading is kept when its world residual is within this many
  /// median residuals of the solution (the length of 3-D Gaussian noise
  /// passes 2.5 medians, 3.85 σ, in 2 readings of 1000) ...
  double median_factor = 2.5;
  /// ... or within this fraction of the field's magnitude (tilt errors
  /// in motion stay below it; a transient field of a tenth of the earth
  /// field does not).
  double min_fraction = 0.02;
};

struct MagWorldTrim {
  std::vector<bool> keep;                            ///< per reading: agrees with one world field
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  ///< hard iron b, sensor frame
  Eigen::Vector3d field = Eigen::Vector3d::Zero();   ///< B₀, 6D world frame
  Eigen::Matrix3d correction = Eigen::Matrix3d::Identity();  ///< soft-iron W
  std::size_t kept = 0;
  double limit = 0;  ///< the world residual above which a reading is left out
  /// RMS world residual of the kept readings per axis (|r|²/3 averaged):
  /// comparable with a sphere fit's radial residual, the sensor noise σ.
  double rms_residual = 0;
  /// Standard error of `offset` in its worst direction, from the least
  /// squares' normal matrix (the offset's dependence on the soft-iron
  /// entries included): large where the orientations leave it free.
  double offset_sigma = 0;
};

/// nullopt when no six readings determine the model (orientations that
/// do not turn) or the inputs differ in length.
std::optional<MagWorldTrim> trim_to_world_field(const std::vector<Eigen::Vector3d>& m,
                                                const std::vector<Eigen::Quaterniond>& q,
                                                const MagWorldTrimOptions& o = {});

}  // namespace demtrack::fusion
