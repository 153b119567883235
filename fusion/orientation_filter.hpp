// Per-IMU orientation filter: raw gyroscope, accelerometer and (optionally)
// magnetometer samples -> orientation of the sensor relative to the earth
// frame ENU (x east, y north, z up), with gyroscope bias estimation, rest
// detection and rejection of magnetic disturbances and of accelerations that
// are not gravity.
//
// Structure (after the VQF method, Laidig & Seel, Information Fusion 2023,
// implemented here from its published description):
//   q_gyr   sensor -> I     strapdown integration of the bias-corrected gyro
//                           in an almost-inertial frame I;
//   q_acc   I -> E_i        inclination correction: the acceleration, rotated
//                           into I and low-pass filtered there (second-order
//                           Butterworth, tau_acc), is turned to vertical; in I
//                           the linear accelerations of a moving sensor
//                           average out while gravity does not;
//   delta   E_i -> E        heading offset about the vertical, corrected from
//                           the magnetometer's horizontal direction with a
//                           first-order gain, frozen while the field is
//                           disturbed or the innovation jumps beyond a few
//                           degrees (OrientationHeadingGate; not in VQF).
//   6D orientation = q_acc * q_gyr (heading arbitrary but drift-limited only
//   by the gyro), 9D orientation = rot_z(delta) * q_acc * q_gyr.
// The bias is a Kalman estimate: from the resting gyro at rest, from the
// inclination corrections during motion.
//
// Quaternions map a vector from the sensor frame to the earth frame:
// v_enu = q * v_sensor * q^-1. Units: rad, rad/s, m/s², µT (the magnetometer
// may use any consistent unit), s, ns.
//
// Robustness: samples whose gyro is non-finite are skipped entirely, a
// non-finite or zero accelerometer (or magnetometer) skips only that
// correction, as does an accelerometer beyond acc_max_m_s2 (a knock or a
// corrupt sample, which the inclination low-pass would otherwise integrate
// into a tilt lasting seconds); every such event is counted. Timestamps that do not increase are
// skipped and counted; gaps longer than max_gap_s are counted and integrated
// over one nominal period only. The output is always a finite unit quaternion.
// Deterministic: the same inputs give bit-identical outputs.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <optional>

#include "fusion/orientation_acc_excursion.hpp"
#include "fusion/orientation_bias_estimator.hpp"
#include "fusion/orientation_filter_params.hpp"
#include "fusion/orientation_heading_gate.hpp"
#include "fusion/orientation_heading_median.hpp"
#include "fusion/orientation_mag_disturbance.hpp"
#include "fusion/orientation_rest_detector.hpp"

namespace demtrack::fusion {

/// Counts of inputs the filter could not use in full.
struct OrientationFilterCounters {
  std::uint64_t samples = 0;          ///< update() calls
  std::uint64_t used = 0;             ///< samples that advanced the filter
  std::uint64_t non_finite_gyro = 0;  ///< skipped: gyro had NaN/inf
  std::uint64_t non_finite_acc = 0;   ///< acc correction skipped: NaN/inf
  std::uint64_t zero_acc = 0;         ///< acc correction skipped: |acc| == 0
  std::uint64_t implausible_acc = 0;  ///< acc correction skipped: |acc| > acc_max_m_s2
  /// Excursions beyond acc_max_m_s2 that rewound the inclination state.
  std::uint64_t acc_excursions = 0;
  /// Plausible acc samples not used: within acc_excursion_hold_s of one beyond.
  std::uint64_t acc_held = 0;
  std::uint64_t non_finite_mag = 0;      ///< mag correction skipped: NaN/inf
  std::uint64_t zero_mag = 0;            ///< mag correction skipped: |mag| == 0
  std::uint64_t non_monotonic_time = 0;  ///< skipped: timestamp not after the previous one
  std::uint64_t bad_dt = 0;              ///< skipped: dt non-finite or <= 0 (update_dt)
  std::uint64_t time_gaps = 0;           ///< dt > max_gap_s
  /// First-heading averaging restarted: the field accepted as undisturbed
  /// was not the first field seen.
  std::uint64_t mag_init_restarts = 0;
  /// Samples left out of the first-heading averaging: the field differed
  /// from the first one (no reference yet) or the accepted one was disturbed.
  std::uint64_t mag_init_skipped = 0;
  /// Heading corrections held back by the innovation gate: a field the
  /// disturbance detector accepted turned the measured heading too far too
  /// fast (OrientationHeadingGate).
  std::uint64_t mag_innovation_held = 0;
  /// Orientation increments not used (non-finite or not a unit quaternion):
  /// the gyro was integrated instead.
  std::uint64_t invalid_delta_q = 0;
};

class OrientationFilter {
 public:
  /// sample_period_s: nominal sampling period of the IMU, s (> 0; a
  /// non-positive or non-finite value falls back to 0.01 s). The internal
  /// filters are designed for this period; the gyro is integrated over the
  /// actual time step.
  explicit OrientationFilter(double sample_period_s, const OrientationFilterParams& params = {});

  /// One sample with a CLOCK_MONOTONIC timestamp in ns. The first sample is
  /// integrated over one nominal period. gyro rad/s, acc m/s², mag µT (or
  /// nullptr: no magnetometer this sample), all in the sensor frame.
  ///
  /// delta_q (or nullptr): the device's own orientation increment over the
  /// nominal sample period ending at this sample, sensor frame at the
  /// period's start → at its end (q(t) = q(t − T) ⊗ Δq), gyro bias
  /// included — what strapdown-integrating IMUs (Xsens "DeltaQ") compute
  /// from their internal high-rate gyro. When given it replaces the
  /// integration of the one gyro sample per period, which misses the
  /// rotation's changes of axis within the period (coning): at 100 Hz and
  /// the rates of a fast arm movement that error is degrees per second. The
  /// rate `gyro` still drives bias estimation and rest detection. A step
  /// longer than 1.5 periods (a lost sample) first integrates the excess
  /// at the rate of the gap's middle, interpolated between the rate before
  /// the gap and the increment's mean rate.
  void update(std::int64_t t_ns, const Eigen::Vector3d& gyro, const Eigen::Vector3d& acc,
              const Eigen::Vector3d* mag = nullptr, const Eigen::Quaterniond* delta_q = nullptr);

  /// One sample taken dt_s seconds after the previous one.
  void update_dt(double dt_s, const Eigen::Vector3d& gyro, const Eigen::Vector3d& acc,
                 const Eigen::Vector3d* mag = nullptr, const Eigen::Quaterniond* delta_q = nullptr);

  /// 9D orientation (sensor -> ENU) once the magnetometer has been used; the
  /// 6D orientation before that or when no magnetometer is fed.
  Eigen::Quaterniond orientation() const;
  /// Magnetometer-free orientation, sensor -> E_i: inclination is
  /// earth-referenced, heading starts at the sensor's initial heading.
  Eigen::Quaterniond orientation_6d() const;
  /// Orientation with magnetometer heading, sensor -> ENU.
  Eigen::Quaterniond orientation_9d() const;
  /// Heading offset E_i -> ENU about the vertical, rad.
  double heading_offset() const { return delta_; }

  /// Gyroscope bias estimate (subtracted from the gyro), rad/s, sensor frame.
  const Eigen::Vector3d& gyro_bias() const { return bias_.bias(); }
  /// Standard deviation of the bias estimate in its worst direction, rad/s.
  double gyro_bias_sigma() const { return bias_.sigma(); }
  /// Sets a known bias (rad/s) and optionally its standard deviation.
  void set_gyro_bias(const Eigen::Vector3d& b, double sigma_rad_s = -1.0) {
    bias_.set_bias(b, sigma_rad_s);
  }

  bool at_rest() const { return rest_.at_rest(); }
  /// True while the magnetic field does not match the accepted undisturbed
  /// reference (and the heading correction is held or slowed).
  bool mag_disturbed() const { return mag_dist_.disturbed(); }
  /// True once a magnetometer sample has corrected the heading.
  bool mag_used() const { return mag_used_; }
  /// Starts the fast first-heading averaging (the median of the headings
  /// over tau_mag, orientation_heading_median.hpp) again: for when the
  /// magnetometer readings have just become better (a hard-iron
  /// calibration was applied), so the heading moves to the corrected field
  /// at once instead of over several tau_mag.
  void restart_heading_average() {
    k_mag_init_ = 1.0;
    mag_init_time_s_ = 0.0;
    heading_gate_.reset();
  }

  const OrientationFilterCounters& counters() const { return counters_; }
  const OrientationFilterParams& params() const { return params_; }
  double sample_period_s() const { return ts_; }

 private:
  void step(double dt_s, const Eigen::Vector3d& gyro, const Eigen::Vector3d& acc,
            const Eigen::Vector3d* mag, const Eigen::Quaterniond* delta_q);
  void integrate_gyro(const Eigen::Vector3d& gyro, double dt_s);
  // The body rate (rad/s, bias included) an increment over one nominal
  // period stands for.
  Eigen::Vector3d mean_rate(const Eigen::Quaterniond& delta_q) const;
  // Applies the device's increment over one nominal period, bias removed.
  void integrate_delta_q(const Eigen::Quaterniond& delta_q);
  bool usable_delta_q(const Eigen::Quaterniond* delta_q);
  // Returns the angular rate (rad/s, E_i frame) of the correction applied.
  Eigen::Vector3d correct_inclination(const Eigen::Vector3d& acc, double dt_s);
  void correct_heading(const Eigen::Vector3d& mag, double gyro_norm, double dt_s);

  OrientationFilterParams params_;
  double ts_ = 0.01;
  Eigen::Quaterniond q_gyr_ = Eigen::Quaterniond::Identity();  // sensor -> I
  Eigen::Quaterniond q_acc_ = Eigen::Quaterniond::Identity();  // I -> E_i
  double delta_ = 0.0;                                         // E_i -> E, rad
  Lowpass<3> acc_lp_;                                          // acceleration in I, m/s²
  OrientationAccExcursion excursion_;

  OrientationBiasEstimator bias_;
  OrientationRestDetector rest_;
  OrientationMagDisturbance mag_dist_;
  OrientationHeadingGate heading_gate_;
  double k_mag_ = 0.0;
  double k_mag_init_ = 1.0;      // 1, 1/2, 1/3, ... for a fast first heading
  HeadingMedian first_heading_;  // the headings while the first heading forms
  double mag_init_time_s_ = 0.0;
  double mag_reject_time_s_ = 0.0;
  double normal_heading_time_s_ = 0.0;  // time the heading gain has been k_mag_
  bool mag_had_reference_ = false;      // the disturbance detector had a reference last sample
  bool mag_used_ = false;

  std::optional<std::int64_t> last_t_ns_;
  std::optional<Eigen::Vector3d> last_gyro_;  // rad/s, the previous sample's, for a gap
  OrientationFilterCounters counters_;
};

}  // namespace demtrack::fusion
