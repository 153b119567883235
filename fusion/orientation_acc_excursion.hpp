// What the inclination correction does around an accelerometer excursion
// beyond its plausible range (a punch, a knock, a saturated reading).
//
// The correction low-passes the acceleration in the almost-inertial frame:
// over a movement that starts and ends at rest, the kinematic part
// averages out and gravity remains. Skipping only the samples beyond the
// range breaks that balance: the rest of the same movement (its start, its
// braking) still enters the low-pass, with nothing to cancel it, and tilts
// the estimate by degrees for several time constants. So at an excursion
// the inclination state goes back to what it was `rewind_s` before it (the
// start of the movement), and corrections stay held until `hold_s` after
// the last sample beyond the range: the gyroscope alone carries the
// orientation through the whole movement.
#pragma once

#include <Eigen/Geometry>
#include <cstddef>
#include <deque>
#include <optional>

#include "fusion/orientation_lowpass.hpp"

namespace demtrack::fusion {

/// The inclination correction's state: the low-pass of the acceleration
/// in the almost-inertial frame I (m/s²) and the correction q_acc (I → E_i).
struct InclinationState {
  Lowpass<3> acc_lp;
  Eigen::Quaterniond q_acc = Eigen::Quaterniond::Identity();
};

class OrientationAccExcursion {
 public:
  /// rewind_s, hold_s: as above (s); ts_s: the sample period (s). rewind_s
  /// or hold_s ≤ 0 turns that part off.
  OrientationAccExcursion(double rewind_s, double hold_s, double ts_s);

  /// A sample beyond the range. The state to go back to when this starts
  /// an excursion (nullopt within one, or with nothing remembered).
  std::optional<InclinationState> beyond_range();
  /// A plausible sample, `dt_s` after the previous one: true while
  /// corrections are held after an excursion (the time counts down).
  bool holding(double dt_s);
  /// The state before a plausible sample corrects it (kept for rewind_s).
  void remember(const InclinationState& s);

 private:
  std::size_t kept_ = 0;  // states remembered: rewind_s / ts
  double hold_s_ = 0.0;
  double hold_left_s_ = 0.0;
  std::deque<InclinationState> states_;  // oldest first
};

}  // namespace demtrack::fusion
