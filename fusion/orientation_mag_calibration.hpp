// Magnetometer hard-iron calibration: a sphere fit to raw readings taken
// while the sensor turns through many orientations.
//
// A magnetometer on a tracker reads m = S·B_sensor + b: the earth field B
// turned into the sensor frame, distorted by the soft-iron matrix S (close
// to identity) and offset by the hard-iron vector b (fields of the
// tracker's own parts, fixed in the sensor frame). An offset of a few µT
// against the ~20 µT horizontal field turns the measured heading by
// several degrees, differently in every orientation, which no heading
// offset can absorb. With S ≈ I the readings lie on a sphere of radius
// |B| about b: |m − b|² = r², linear in (b, r² − |b|²):
//   2 mᵀ b + c = |m|²,  c = r² − |b|².
// Solved by least squares, twice: the second pass leaves out the readings
// the first fit does not explain (a tool brought near the sensor). When
// the result is still not one sphere — a disturbance lasting a fifth of
// the rotations pulls a plain least-squares fit so far that the trim after
// it keeps the wrong readings — the fit starts again from a robust one:
// the least median of squares over spheres through four readings. Not
// always from there: trimmed to the robust sphere's tight band, the
// readings lose the ones soft iron moves off it, and fits that least
// squares gets right come out worse.
//
// Soft iron (S ≠ I) makes the surface an ellipsoid; a second fit of the
// general ellipsoid (centre and symmetric shape, 9 parameters) removes
// it when the orientations determine it.
//
// The fit is trusted only when the orientations span enough of the
// sphere: the offset's standard error from the normal equations and the
// residual must be small (rotating about one axis only leaves the offset
// along that axis free).
//
// Given the vertical with each reading, the soft iron's rotation part
// is removed too (orientation_mag_alignment.hpp).
//
// Units: whatever the readings use (µT in the fuser). Frame: the sensor's.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "fusion/orientation_mag_alignment.hpp"
#include "fusion/orientation_mag_world_trim.hpp"

namespace demtrack::fusion {

struct MagSphereOptions {
  std::size_t min_samples = 200;  ///< readings before a fit is tried
  /// Largest accepted standard error of the offset in its worst direction
  /// (µT): about 1° of heading in a 20 µT horizontal field is 0.35 µT.
  double max_offset_sigma = 0.3;
  /// A reading whose distance from the sphere exceeds this many RMS
  /// residuals of the first pass (and at least min_outlier) is left out.
  double outlier_factor = 3.0;
  double min_outlier = 0.5;  ///< µT
  /// Spheres through four readings tried by the robust restart (0 = no
  /// restart). Deterministic: the readings are drawn by a fixed-seed
  /// generator.
  std::size_t robust_trials = 300;
  /// Largest accepted RMS residual of the final fit (the ellipsoid when it
  /// is used), as a fraction of the radius: noise stays well below, a
  /// disturbance that pulled the fit does not (1.5 % of the earth field is
  /// ~0.7 µT; good fits leave the sensor noise, ~0.25 µT).
  double max_rms_fraction = 0.015;
  /// Also fit an ellipsoid (soft iron: the readings lie on mᵀQm-type
  /// surfaces, not spheres, and a sphere fit to part of one is pulled off
  /// centre by up to radius × distortion). Used when its offset's standard
  /// error is at most max_offset_sigma (or the looser limit below) and its
  /// axes differ from their mean by at most max_axis_deviation; otherwise
  /// the sphere stands.
  bool ellipsoid = true;
  double max_axis_deviation = 0.1;
  /// When the sphere's RMS residual exceeds the ellipsoid's by this
  /// factor, the soft iron shows and the sphere's offset is biased by it
  /// (its sigma covers noise only): the ellipsoid is then used up to
  /// soft_iron_sigma_factor × max_offset_sigma. On the simulated trainees
  /// (full plan, 24 rigs) the arm joints' mean RMSE went from 2.16° to
  /// 2.00°; ratios 1.1–1.15 and factors 2–3 gave the same fits (8 rigs).
  double soft_iron_residual_ratio = 1.15;
  double soft_iron_sigma_factor = 2.0;
  /// With the vertical given per reading: also remove the soft iron's
  /// rotation part, which magnitudes cannot show
  /// (orientation_mag_alignment.hpp). On the simulated trainees (full
  /// plan, 24 rigs) the arm joints' mean RMSE went from 2.00° to 1.92°;
  /// on seeds 2024/77 the arm IMUs' mean heading errors from 0.4–4.9° to
  /// 0.03–1.8°.
  bool align_to_gravity = true;
  MagAlignmentOptions alignment;
  /// With the 6D orientation given per reading: fit only the readings
  /// that agree with one field in the world frame
  /// (orientation_mag_world_trim.hpp), so that a transient field during
  /// the calibration neither pulls the centre nor rejects the fit. When
  /// that left readings out, the world-frame fit's own offset and
  /// correction are the result, also where the sphere failed: it uses
  /// each reading's direction as
  /// well as its length, so the orientations taken away thin it less than
  /// they thin the sphere or the ellipsoid. On the disturbed IMUs of a
  /// simulated trainee (scripted seed 303) its offsets were 0.2–0.6 µT
  /// from the truth, the ellipsoid's 0.3–1.1 µT; run-mocap's arm mean over
  /// seeds 1–3 went from 1.07° to 0.91°. That result must pass the
  /// sphere's tests too (max_offset_sigma, max_rms_fraction), on the
  /// world fit's own standard error and residual.
  bool world_trim = true;
  MagWorldTrimOptions world;
};

struct MagSphere {
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  ///< hard-iron b, sensor frame
  /// Soft-iron correction W (volume-preserving): corrected readings are
  /// W (m − b). Identity for a sphere fit; from the ellipsoid fit when the
  /// readings determine one (see MagSphereOptions); times the gravity
  /// alignment's rotation when there is one (then not symmetric).
  Eigen::Matrix3d correction = Eigen::Matrix3d::Identity();
  bool ellipsoid = false;  ///< the correction came from an ellipsoid fit
  bool robust = false;     ///< from the robust restart (see the file comment)
  /// Offset and correction from the world-frame fit, which had left out
  /// readings (see MagSphereOptions::world_trim); the figures below are
  /// then that fit's.
  bool world = false;
  double radius = 0;  ///< |B| as measured
  /// Over the kept readings: of |m − b| − r (sphere), |W (m − b)| − r
  /// (ellipsoid), or the world residual per axis (world).
  double rms_residual = 0;
  double offset_sigma = 0;  ///< standard error of b in its worst direction
  std::size_t used = 0;     ///< readings kept in the final pass
  /// The rotation part found from gravity (already in `correction`), or
  /// nullopt with the reason in alignment_error.
  std::optional<MagAlignment> alignment;
  std::string alignment_error;
};

class MagSphereFit {
 public:
  /// Non-finite readings are counted and ignored. `up`: the ENU vertical
  /// in the sensor frame at this reading (unit, from the orientation
  /// filter's inclination), for the gravity alignment; readings given
  /// without one leave the fit without it.
  void add(const Eigen::Vector3d& m);
  void add(const Eigen::Vector3d& m, const Eigen::Vector3d& up);
  /// `q`: the 6D orientation at this reading (sensor → a world frame with
  /// z up and any heading, from gyroscope and accelerometer only), which
  /// gives the vertical and the world-frame trim.
  void add(const Eigen::Vector3d& m, const Eigen::Quaterniond& q);
  std::size_t samples() const { return samples_.size(); }
  std::size_t rejected() const { return rejected_; }
  void clear();

  /// The fit, or nullopt and `error` ("too few readings", "the
  /// orientations do not span the sphere", ...).
  std::optional<MagSphere> fit(const MagSphereOptions& o, std::string* error) const;

 private:
  std::vector<Eigen::Vector3d> samples_;
  std::vector<Eigen::Vector3d> up_;    // parallel to samples_ while every reading had one
  std::vector<Eigen::Quaterniond> q_;  // likewise
  std::size_t rejected_ = 0;
};

}  // namespace demtrack::fusion
