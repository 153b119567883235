// Decimation of the frame stream to an output's rate_hz, on frame time
// (CLOCK_MONOTONIC ns), so replay at any speed decimates the same way.
#pragma once

#include <cstdint>

namespace demtrack::daemon {

class OutputRate {
 public:
  /// rate_hz ≤ 0 or not finite: every frame passes.
  explicit OutputRate(double rate_hz);
  /// True when the frame at `t_ns` is due. Frames earlier than a tenth of
  /// a period before the due time are skipped; after a gap of more than a
  /// period the schedule restarts at the frame.
  bool due(std::int64_t t_ns);

 private:
  std::int64_t period_ns_ = 0;
  std::int64_t next_ns_ = 0;
  bool started_ = false;
};

}  // namespace demtrack::daemon
