// The pipeline's output clock (devices/pipeline/pipeline.hpp): which output ticks
// are due, as plain arithmetic on CLOCK_MONOTONIC ns, so the tick rule is
// testable on its own.
//
// Ticks are the multiples of the period. The first tick is the first
// multiple at or after the first time the clock sees. A packet at t makes
// every pending tick T < t due (next_before); advance_to(t) every pending
// tick T ≤ t (next_through). Each tick is handed out exactly once, in
// increasing order.
//
// A time more than kMaxTickGapNs past the next pending tick (a broken
// recording, a device with a wild clock) would mean millions of frames of
// nothing; the clock then restarts at the first multiple at or after that
// time and counts a jump, instead of stalling the pipeline.
#pragma once

#include <cstdint>
#include <optional>

namespace demtrack {

/// Largest gap (ns) of pending ticks the clock fills with frames.
inline constexpr std::int64_t kMaxTickGapNs = 60'000'000'000;

class OutputClock {
 public:
  /// Precondition: period_ns > 0.
  explicit OutputClock(std::int64_t period_ns) : period_ns_(period_ns) {}

  /// The next pending tick strictly before t_ns, marked emitted; nullopt
  /// when none is due. Call until nullopt before handling a packet at t_ns.
  std::optional<std::int64_t> next_before(std::int64_t t_ns);
  /// The next pending tick at or before t_ns, marked emitted; nullopt when
  /// none is due.
  std::optional<std::int64_t> next_through(std::int64_t t_ns);

  /// The last tick handed out; nullopt before the first.
  std::optional<std::int64_t> last_tick() const { return last_; }
  /// The tick that will be handed out next; nullopt before the first time seen.
  std::optional<std::int64_t> pending_tick() const {
    return started_ && !exhausted_ ? std::optional<std::int64_t>(next_) : std::nullopt;
  }
  std::int64_t period_ns() const { return period_ns_; }
  /// Times the clock restarted over a gap longer than kMaxTickGapNs.
  std::uint64_t jumps() const { return jumps_; }

 private:
  /// Starts the clock at t_ns or skips over a too-long gap up to it.
  void see(std::int64_t t_ns);
  std::optional<std::int64_t> take();

  std::int64_t period_ns_;
  std::int64_t next_ = 0;
  std::optional<std::int64_t> last_;
  bool started_ = false;
  bool exhausted_ = false;  // the next multiple does not fit in int64
  std::uint64_t jumps_ = 0;
};

/// The first multiple of period_ns at or after t_ns; nullopt when it does
/// not fit in int64. Precondition: period_ns > 0.
std::optional<std::int64_t> first_multiple_at_or_after(std::int64_t t_ns, std::int64_t period_ns);

}  // namespace demtrack
