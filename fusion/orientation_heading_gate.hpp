// Heading-innovation gate for the magnetometer correction. The disturbance
// detector (OrientationMagDisturbance) sees a field whose norm or dip
// changed; a transient field from the side (a tool brought near) changes
// neither much but still turns the measured heading: 5 µT across a 20 µT
// horizontal field turns it by 14° while the norm changes by 0.5 %. With
// the gyro bias estimated, the gyro-propagated heading drifts by a fraction
// of a degree per minute, so an innovation (measured − estimated heading)
// beyond a few degrees that appears within seconds is the field, not the
// estimate: it is held back. One that persists is the estimate's own error
// (a long disturbance, a drift, a new room) and is let through until the
// estimate is back within the gate.
//
// "Persists" is counted leakily: time beyond the gate adds up, time within
// it drains the sum at the same rate. An estimate that is off by about the
// gate sees innovations that straddle it; a reset of the count at every
// crossing would hold such an estimate back for good.
#pragma once

#include "fusion/orientation_filter_params.hpp"

namespace demtrack::fusion {

class OrientationHeadingGate {
 public:
  /// Uses mag_innovation_gate_deg and mag_innovation_persist_s.
  explicit OrientationHeadingGate(const OrientationFilterParams& p);

  /// error_rad: measured heading − estimated heading, wrapped, rad; dt_s:
  /// time since the previous call, s. True if this sample's heading
  /// correction may be applied.
  bool pass(double error_rad, double dt_s);
  /// Forgets the time held (the heading estimate was just reset).
  void reset();
  /// True while the last innovation was held back.
  bool holding() const { return holding_; }

 private:
  double gate_rad_ = 0.0;  // 0: no gate
  double persist_s_ = 0.0;
  double beyond_s_ = 0.0;  // leaky count of time beyond the gate, s
  bool open_ = false;      // a persistent innovation is being let through
  bool holding_ = false;
};

}  // namespace demtrack::fusion
