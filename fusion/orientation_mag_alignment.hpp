// The rotation part of the soft iron, from gravity.
//
// A magnetometer reads m = S·B_sensor + b. The ellipsoid fit finds b and a
// symmetric W with |W (m − b)| = |B| in every orientation, but magnitudes
// cannot show a rotation: W·S is a rotation R, so the corrected field is
// the true one turned by R (the soft iron's antisymmetric part, and any
// misalignment of the magnetometer's axes against the accelerometer's).
// One degree of R tips the 44 µT vertical field into the 20 µT horizontal
// one by 0.8 µT, which turns the measured heading by up to 2.2°,
// differently in every orientation.
//
// Gravity shows it: the angle between the earth field and the vertical
// (the dip) is the same in every orientation, so with u_i the vertical in
// the sensor frame (from the orientation filter's inclination) and w_i the
// corrected field's direction, R⁻¹ is the rotation A that makes uᵢ·(A wᵢ)
// one constant c. With A = exp([θ]×) ≈ I + [θ]× this is linear in (θ, c):
//   θ·(wᵢ × uᵢ) − c = −uᵢ·wᵢ,
// solved by least squares and iterated from the rotated directions.
// Trusted when the orientations determine θ (its standard error from the
// normal equations; rotations about the vertical alone leave θ along it
// free) and when it leaves the dip residual smaller.
//
// Frames: m, w and u in the sensor frame; u is the ENU +z (up) direction
// seen from the sensor (unit). Angles in rad.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

namespace demtrack::fusion {

struct MagAlignmentOptions {
  std::size_t min_samples = 200;  ///< readings with a vertical before it is tried
  /// Largest accepted standard error of θ in its worst direction, rad
  /// (0.3°: the alignment must be surer than the error it removes).
  double max_sigma_rad = 0.3 * 3.14159265358979323846 / 180.0;
  /// Largest accepted rotation, rad: soft iron and axis misalignment are a
  /// few degrees; more is a tilt error or a disturbance, not the sensor.
  double max_angle_rad = 10.0 * 3.14159265358979323846 / 180.0;
};

struct MagAlignment {
  /// A: the rotation that, applied after W (m − b), puts the corrected
  /// field at one dip angle from the vertical (sensor frame to sensor frame).
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  double angle_rad = 0;           ///< |θ|
  double sigma_rad = 0;           ///< standard error of θ, worst direction
  double dip_rms_before_rad = 0;  ///< RMS of uᵢ·wᵢ about its mean, as an angle
  double dip_rms_after_rad = 0;   ///< the same after A
};

/// `fields`: corrected readings W (m − b) (any length, not zero); `up`:
/// the sensor-frame vertical at each reading (unit); only entries with
/// keep[i] set are used. nullopt and `error` when it is not trusted.
std::optional<MagAlignment> align_to_gravity(const std::vector<Eigen::Vector3d>& fields,
                                             const std::vector<Eigen::Vector3d>& up,
                                             const std::vector<bool>& keep,
                                             const MagAlignmentOptions& o, std::string* error);

}  // namespace demtrack::fusion
