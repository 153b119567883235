#include "fusion/orientation_acc_excursion.hpp"

#include <cmath>

namespace demtrack::fusion {

OrientationAccExcursion::OrientationAccExcursion(double rewind_s, double hold_s, double ts_s)
    : kept_(rewind_s > 0.0 && ts_s > 0.0 ? static_cast<std::size_t>(std::ceil(rewind_s / ts_s))
                                         : 0),
      hold_s_(std::max(0.0, hold_s)) {}

std::optional<InclinationState> OrientationAccExcursion::beyond_range() {
  const bool starts = hold_left_s_ <= 0.0;
  hold_left_s_ = hold_s_;
  if (!starts || states_.empty()) return std::nullopt;
  InclinationState before = states_.front();
  states_.clear();
  return before;
}

bool OrientationAccExcursion::holding(double dt_s) {
  if (hold_left_s_ <= 0.0) return false;
  hold_left_s_ -= dt_s;
  return true;
}

void OrientationAccExcursion::remember(const InclinationState& s) {
  if (kept_ == 0) return;
  states_.push_back(s);
  while (states_.size() > kept_) states_.pop_front();
}

}  // namespace demtrack::fusion
