#include "fusion/orientation_heading_gate.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace demtrack::fusion {

OrientationHeadingGate::OrientationHeadingGate(const OrientationFilterParams& p)
    : gate_rad_(std::max(p.mag_innovation_gate_deg, 0.0) * std::numbers::pi / 180.0),
      persist_s_(std::max(p.mag_innovation_persist_s, 0.0)) {}

bool OrientationHeadingGate::pass(double error_rad, double dt_s) {
  holding_ = false;
  if (gate_rad_ <= 0.0) return true;
  if (std::abs(error_rad) <= gate_rad_) {
    beyond_s_ = std::max(beyond_s_ - dt_s, 0.0);
    if (beyond_s_ == 0.0) open_ = false;
    return true;
  }
  if (open_) return true;
  beyond_s_ += dt_s;
  if (beyond_s_ >= persist_s_) {
    open_ = true;
    return true;
  }
  holding_ = true;
  return false;
}

void OrientationHeadingGate::reset() {
  beyond_s_ = 0.0;
  open_ = false;
  holding_ = false;
}

}  // namespace demtrack::fusion
