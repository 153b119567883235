// Finger angles and their rates from a glove's reports, by a model of the
// glove's dynamics instead of differencing noisy angles.
//
// A bend sensor's angle carries white noise (ADC, amplifier) of a few
// tenths of a degree per report; differencing two reports 13 ms apart
// turns that into tens of °/s, as large as the fingers' own motion. So
// each of the hand's angles is tracked by a Kalman filter with the
// constant-velocity model of a joint driven by white angular acceleration
// (spectral density `accel_psd`): state (θ, θ̇), one measurement of θ per
// report with 1σ `angle_noise`. Every angle of a report shares the same
// timing and noise, so the twenty filters of a hand share one covariance
// and one gain (one 2×2 Riccati step per report, not twenty).
//
// A frame that falls due after reports later than its own time (the
// pipeline's output delay) gets the smoothed state instead
// (Rauch–Tung–Striebel over the reports after it): the rate at t from
// reports on both sides of t has neither the filter's lag nor its noise.
//
// Units: rad, rad/s, ns on the host timeline.
#pragma once

#include <cstdint>
#include <deque>

#include "fusion/anatomy.hpp"

namespace demtrack::fusion {

struct GloveRateFilterParams {
  /// Spectral density of the fingers' angular acceleration, rad²/s³: how
  /// quickly a finger's rate may change between reports. Larger follows
  /// fast grasps more closely with noisier rates.
  double accel_psd = 5.0;
  /// 1σ of one report's angle error, rad (the glove's noise after its
  /// calibration's gain; ≈ 0.2°).
  double angle_noise = 0.004;
  /// 1σ of the rate assumed at the first report or after a gap, rad/s.
  double initial_rate = 2.0;
  /// Reports further apart than this (ns) restart the filter: the hand
  /// may have done anything in between.
  std::int64_t max_gap_ns = 250'000'000;
};

/// The hand's filtered angles and rates at one report.
struct GloveState {
  std::int64_t t_ns = 0;
  anat::HandAngles angle;  ///< rad
  anat::HandAngles rate;   ///< rad/s
  /// The covariance every angle shares: var θ (rad²), cov θθ̇, var θ̇.
  double p00 = 0, p01 = 0, p11 = 0;
  /// The first report after a restart (nothing before it to smooth with).
  bool restart = true;
};

/// The state's angles carried on along its rates for dt_s seconds
/// (negative: back), θ + θ̇·dt.
anat::HandAngles advance(const GloveState& s, double dt_s);

class GloveRateFilter {
 public:
  explicit GloveRateFilter(GloveRateFilterParams params = {});

  /// One report's measured angles at t_ns (after the last one's); returns
  /// the filtered state at t_ns.
  const GloveState& update(std::int64_t t_ns, const anat::HandAngles& measured);
  /// Forgets everything: the next report starts afresh.
  void reset() { started_ = false; }

  /// The state at t_ns from `history` (the filtered states update()
  /// returned, oldest first): t_ns between two of them, smoothed with every
  /// later one; at or after the newest, predicted from it. nullopt when
  /// history is empty or t_ns is before its first state.
  std::optional<GloveState> at(const std::deque<GloveState>& history, std::int64_t t_ns) const;

 private:
  GloveRateFilterParams params_;
  bool started_ = false;
  GloveState state_;
};

}  // namespace demtrack::fusion
