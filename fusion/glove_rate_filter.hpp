// Finger angles and their rates from a glove's reports, by a model of the
// glove's dynamics instead of differencing noisy angles.
//
// A bend sensor's angle carries white noise (ADC, amplifier) of a few
// tenths of a degree per report; differencing two reports 13 ms apart
// turns that into tens of °/s, as large as the fingers' own motion. So
// each of the hand's angles is tracked by a Kalman filter with the
// constant-velocity model of a joint driven by white angular acceleration.
//
// Fingers hold still or sweep steadily, then change their rate within a
// report or two (a grasp, a tap, a press starting or stopping). One
// acceleration density cannot serve both: small, and a grasp's rate lags
// behind; large, and a still finger's rate is noise. So each angle runs
// three such models, "steady", "agile" and "fast" (a grasp's start, a
// tap's turn), combined by the interacting multiple model
// estimator (IMM): the models' states are mixed by the probabilities of
// staying or switching (mean dwell times), each is updated with the
// report, and the report's likelihood under each re-weights them. Each
// angle has its own weights (fingers move independently); what a frame
// gets is the weighted mean state and its covariance (moment-matched).
//
// A frame that falls due after reports later than its own time (the
// pipeline's output delay) gets the smoothed state instead
// (Rauch–Tung–Striebel over the reports after it, on the combined state
// with each step's weighted acceleration density): the rate at t from
// reports on both sides of t has neither the filter's lag nor its noise.
//
// Units: rad, rad/s, ns on the host timeline.
#pragma once

#include <array>
#include <cstdint>
#include <deque>
#include <optional>

#include "fusion/anatomy.hpp"

namespace demtrack::fusion {

struct GloveRateFilterParams {
  /// Spectral densities of a finger's angular acceleration, rad²/s³, in
  /// the three models: how quickly its rate may change between reports
  /// while it holds still or sweeps steadily, while it starts, stops or
  /// turns, and while it taps or flicks. One agile density cannot serve
  /// both kinds of change: low, and it lags a tap; high, and a slow
  /// hand's rate is noise. (Chosen on the scripted hands of fourteen
  /// simulation seeds and nine scripted sessions together, bench/README.md:
  /// with two models, the agile density chosen on three seeds, 10, left
  /// the fast hands of other seeds with a rate error of a third of their
  /// speed.)
  double steady_accel_psd = 0.02;
  double agile_accel_psd = 5.0;
  double fast_accel_psd = 100.0;
  /// Mean time a finger stays in each model, s: the models' switching
  /// probabilities per report (steady ↔ agile ↔ fast). A start or stop of
  /// a grasp or a tap takes a few reports (0.2 s), the holds and sweeps
  /// between them seconds; a longer agile dwell keeps the agile model's
  /// noisy rate in the mix after the finger has settled.
  double steady_dwell_s = 3.0;
  double agile_dwell_s = 0.4;
  double fast_dwell_s = 0.2;
  /// 1σ of one report's angle error, rad (the glove's noise after its
  /// calibration's gain; ≈ 0.2°); with update()'s per-angle noise, its
  /// floor. (0.003 with the fuser's per-angle noise: chosen on scripted
  /// sessions and the dev clips of three seeds together.)
  double angle_noise = 0.003;
  /// 1σ of the rate assumed at the first report or after a gap, rad/s.
  double initial_rate = 2.0;
  /// Reports further apart than this (ns) restart the filter: the hand
  /// may have done anything in between.
  std::int64_t max_gap_ns = 250'000'000;
};

/// The number of angles in anat::HandAngles (each tracked on its own).
inline constexpr std::size_t kHandAngleCount = sizeof(anat::HandAngles) / sizeof(double);

/// The covariance of one angle's (θ, θ̇): var θ (rad²), cov θθ̇, var θ̇.
struct AngleCovariance {
  double p00 = 0, p01 = 0, p11 = 0;
};

/// The hand's filtered angles and rates at one report.
struct GloveState {
  std::int64_t t_ns = 0;
  anat::HandAngles angle;  ///< rad
  anat::HandAngles rate;   ///< rad/s
  /// Per angle (in HandAngles' order): the combined covariance, and the
  /// acceleration density (rad²/s³) of the step into this report, the
  /// models' densities weighted by their probabilities.
  std::array<AngleCovariance, kHandAngleCount> covariance{};
  std::array<double, kHandAngleCount> step_accel_psd{};
  /// Per angle, the probability of the agile and fast models together:
  /// that the finger's rate is changing quickly.
  std::array<double, kHandAngleCount> agile{};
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
  /// the filtered state at t_ns. `noise`, when given: per angle (in
  /// HandAngles' order) the 1σ of this report's angle error, rad — the
  /// sensor's noise through the calibration's local gain, large where the
  /// response curve is steep; params' angle_noise is its floor.
  const GloveState& update(std::int64_t t_ns, const anat::HandAngles& measured,
                           const std::array<double, kHandAngleCount>* noise = nullptr);
  /// Forgets everything: the next report starts afresh.
  void reset() { started_ = false; }

  /// The state at t_ns from `history` (the filtered states update()
  /// returned, oldest first): t_ns between two of them, smoothed with every
  /// later one; at or after the newest, predicted from it. nullopt when
  /// history is empty or t_ns is before its first state.
  std::optional<GloveState> at(const std::deque<GloveState>& history, std::int64_t t_ns) const;

 private:
  /// One model's estimate of one angle.
  struct ModelEstimate {
    double angle = 0, rate = 0;
    AngleCovariance p;
  };
  /// The models of one angle, [steady, agile, fast], with their
  /// probabilities.
  static constexpr std::size_t kModels = 3;
  struct AngleModels {
    std::array<ModelEstimate, kModels> model;
    std::array<double, kModels> weight{};
  };
  void restart(std::int64_t t_ns, const anat::HandAngles& measured);
  /// The models' acceleration densities and dwell times, in model order.
  std::array<double, kModels> densities() const;
  std::array<double, kModels> dwells() const;
  /// The weighted mean of the estimates with its covariance (the spread
  /// between them included).
  static ModelEstimate moment_matched(const std::array<ModelEstimate, kModels>& models,
                                      const std::array<double, kModels>& weight);

  GloveRateFilterParams params_;
  bool started_ = false;
  GloveState state_;
  std::array<AngleModels, kHandAngleCount> models_{};
};

}  // namespace demtrack::fusion
