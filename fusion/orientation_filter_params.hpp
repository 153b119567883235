// Tuning parameters of the per-IMU orientation filter (OrientationFilter).
//
// The defaults are the published defaults of the VQF method (Laidig & Seel,
// Information Fusion 2023), on which the filter's structure is based; they do
// not depend on the sampling rate. Angular quantities are stated in degrees
// (and °/s) here because that is how they are tuned and published; the
// filter converts them once.
#pragma once

namespace demtrack::fusion {

struct OrientationFilterParams {
  // --- Correction time constants -------------------------------------------
  /// Time constant of the second-order Butterworth low-pass applied to the
  /// acceleration in the almost-inertial frame, s. Larger trusts the gyroscope
  /// more; cutoff fc = sqrt(2) / (2 pi tau_acc).
  double tau_acc_s = 3.0;
  /// Time constant of the first-order heading correction from the
  /// magnetometer, s.
  double tau_mag_s = 9.0;

  // --- Features -------------------------------------------------------------
  bool motion_bias_estimation = true;  ///< gyro bias from the inclination correction during motion
  bool rest_bias_estimation = true;    ///< rest detection and gyro bias from the resting gyro
  bool mag_disturbance_rejection = true;  ///< detect and reject disturbed magnetic fields

  // --- Gyroscope bias Kalman filter ------------------------------------------
  double bias_sigma_init_dps = 0.5;  ///< initial bias uncertainty (1 sigma), °/s
  /// Time in which the bias uncertainty grows from 0 to 0.1 °/s (sets the
  /// random-walk process noise), s.
  double bias_forgetting_time_s = 100.0;
  double bias_clip_dps = 2.0;          ///< largest plausible bias per axis, °/s
  double bias_sigma_motion_dps = 0.1;  ///< converged uncertainty from motion updates, °/s
  /// Relative weight of the zero pseudo-measurement that lets the bias
  /// component about the vertical (unobservable from gravity) decay.
  double bias_vertical_forgetting_factor = 0.0001;
  /// In 9D, also let the heading corrections (while the field is undisturbed)
  /// update the bias about the vertical, which gravity cannot observe. Not in
  /// the published VQF, which keeps the magnetometer out of bias estimation.
  /// Off by default: on the BROAD development trials it made the undisturbed
  /// fast trial worse (orientation-dependent magnetometer errors get read as
  /// bias), so it is offered for well-calibrated magnetometers only. It
  /// learns from the corrections the innovation gate below lets through:
  /// a vertical bias of tenths of a degree per second makes innovations the
  /// gate holds back for seconds, so such a bias is learnt with the gate off.
  bool mag_bias_estimation = false;
  double bias_sigma_rest_dps = 0.03;  ///< converged uncertainty from rest updates, °/s

  // --- Rest detection ---------------------------------------------------------
  double rest_min_time_s = 1.5;          ///< time within the thresholds before rest is declared, s
  double rest_filter_tau_s = 0.5;        ///< low-pass giving the reference signals, s
  double rest_threshold_gyro_dps = 2.0;  ///< |gyro - lowpass(gyro)|, °/s
  double rest_threshold_acc_m_s2 = 0.5;  ///< |acc - lowpass(acc)|, m/s²
  /// A slow, steady rotation passes both thresholds above and would be read
  /// as bias: the direction of the low-pass filtered acceleration must also
  /// stay within rest_tilt_floor_deg + rest_tilt_rate_dps · t of where it
  /// was t seconds ago, compared against an anchor taken afresh every
  /// rest_tilt_window_s (floor and rate 0 = no such check). Turns faster
  /// than rate + floor / window about a horizontal axis end the rest.
  double rest_tilt_floor_deg = 0.2;
  double rest_tilt_rate_dps = 0.1;
  double rest_tilt_window_s = 2.0;

  // --- Magnetic disturbance detection -------------------------------------------
  double mag_current_tau_s = 0.05;      ///< smoothing of the current norm and dip, s
  double mag_ref_tau_s = 20.0;          ///< adaptation of the accepted reference, s
  double mag_norm_threshold = 0.1;      ///< |norm - ref| / ref that counts as disturbed
  double mag_dip_threshold_deg = 10.0;  ///< |dip - ref dip| that counts as disturbed, °
  double mag_new_time_s = 20.0;  ///< time a new homogeneous field must persist to be accepted, s
  double mag_new_first_time_s = 5.0;  ///< same, for the very first reference, s
  double mag_new_min_gyro_dps =
      20.0;  ///< only movement faster than this counts toward acceptance, °/s
  double mag_min_undisturbed_time_s =
      0.5;                                 ///< time within thresholds before "undisturbed" again, s
  double mag_max_rejection_time_s = 60.0;  ///< longest full rejection, s
  /// After mag_max_rejection_time_s, heading is corrected this many times
  /// slower; the rejection budget refills at this rate in an undisturbed field.
  double mag_rejection_factor = 2.0;
  /// Heading innovation gate (OrientationHeadingGate): a measured heading
  /// more than this far from the gyro-propagated estimate, in a field the
  /// detector above accepts, is held back as a transient field from the
  /// side, °; 0 = no gate. Not applied during the first-heading averaging.
  /// Not in the published VQF. On the BROAD development trials (9D mean
  /// total RMSE 1.891° without, 1.602° with; the attached-magnet trial
  /// worse, 1.788° to 2.497°, the two undisturbed ones better) and on the
  /// simulated trainees' arms (eight seeds, 2.79° to 2.43°).
  double mag_innovation_gate_deg = 3.0;
  /// Time beyond the gate (counted leakily: time within it drains the
  /// count) after which the innovation is the estimate's own error and
  /// corrects the heading again, s.
  double mag_innovation_persist_s = 3.0;

  // --- Accelerometer plausibility --------------------------------------------
  /// Largest specific force (m/s²) an accelerometer sample may show and still
  /// correct the inclination; a larger one is a knock, a saturated reading or
  /// a corrupted sample and is skipped (and counted). The inclination
  /// low-pass integrates its input, so one such sample would otherwise tilt
  /// the estimate for several tau_acc (one sample of 300 g tilts it by tens
  /// of degrees). 16 g, the full scale of the consumer IMUs trackers use;
  /// 0 or less disables the check.
  double acc_max_m_s2 = 16.0 * 9.80665;
  /// Around such a sample (orientation_acc_excursion.hpp): the inclination
  /// state goes back by acc_excursion_rewind_s (the movement's start) and
  /// corrections are held until acc_excursion_hold_s after the last one
  /// (its braking), s.
  double acc_excursion_rewind_s = 0.2;
  double acc_excursion_hold_s = 0.3;

  // --- Timing robustness ----------------------------------------------------------
  /// A timestamp step longer than this is a gap: the gyro is integrated over
  /// one nominal period only (the motion during the gap is unknown) and rest
  /// detection restarts, s.
  double max_gap_s = 0.25;
};

}  // namespace demtrack::fusion
