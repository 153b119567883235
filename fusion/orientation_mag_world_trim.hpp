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
// Solved robustly, then by least squares over the readings the solution
// explains (twice). The robust start is fitted to stretches of time, not
// to single readings: a transient lasts seconds, so readings next to each
// other are clean or disturbed together, and a field that drifts in slowly
// (a weak tool, or the edges of a strong one's approach) is bent into a
// fit of scattered readings by the model's seventeen unknowns, which then
// passes for one field. So the readings are cut into blocks (half a
// second), every set of three blocks is solved, and the solution that
// explains the most of all readings best is kept: the least 35th
// percentile of residuals, which stays on the clean readings while fewer
// than two thirds are disturbed (the median, as least median of squares
// has it, gives way at half). Sessions too short for blocks start from
// six single readings instead. On 160 simulated trainees (scripted, seeds
// 1–160) the arms' mean error went from 0.65° / 0.60° to 0.57° / 0.57°
// (seeds 1–80 / 81–160), the seeds whose calibration a tool had spoilt
// (4° and 10° on one arm) among them.
//
// The limit between kept and left out is a multiple of the lower quartile
// of the residuals (of the median before), so readings disturbed at the
// edge of the transient do not widen it. On the simulated trainees the
// quartile residual is the sensor noise; tilt errors in motion are
// covered by the limit's floor.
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
  /// Robust start: readings per block (0.5 s at the trackers' 100 Hz)
  /// and the fraction of the residuals whose largest scores a solution.
  std::size_t block_readings = 50;
  double start_quantile = 0.35;
  /// Solutions tried: every set of three blocks, or this many of them
  /// drawn (fixed seed) when there are more ...
  std::size_t max_block_sets = 2000;
  /// ... and, with fewer than six blocks, this many of six single
  /// readings (fixed-seed draws).
  std::size_t trials = 200;
  /// A reading is kept when its world residual is within this many lower
  /// quartiles of the residuals (the length of 3-D Gaussian noise has its
  /// lower quartile at 1.10 σ: 3.0 σ, passed by 3 readings of 100) ...
  double quartile_factor = 2.75;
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
