#include "daemon/outputs/output_rate.hpp"

#include <cmath>

namespace demtrack::daemon {

OutputRate::OutputRate(double rate_hz) {
  if (std::isfinite(rate_hz) && rate_hz > 0) {
    period_ns_ = static_cast<std::int64_t>(std::llround(1e9 / rate_hz));
  }
}

bool OutputRate::due(std::int64_t t_ns) {
  if (period_ns_ <= 0) return true;
  if (!started_ || t_ns < next_ns_ - period_ns_ || t_ns >= next_ns_ + period_ns_) {
    // First frame, time went backwards (new replay), or a gap: restart.
    started_ = true;
    next_ns_ = t_ns + period_ns_;
    return true;
  }
  if (t_ns + period_ns_ / 10 < next_ns_) return false;
  next_ns_ += period_ns_;
  return true;
}

}  // namespace demtrack::daemon
