#include "devices/pipeline/pipeline_clock.hpp"

namespace demtrack {

std::optional<std::int64_t> first_multiple_at_or_after(std::int64_t t_ns, std::int64_t period_ns) {
  // Integer division truncates towards zero, which already rounds a
  // negative quotient up; only a positive remainder needs one more period.
  std::int64_t q = t_ns / period_ns;
  if (t_ns % period_ns > 0) ++q;
  std::int64_t out = 0;
  if (__builtin_mul_overflow(q, period_ns, &out)) return std::nullopt;
  return out;
}

void OutputClock::see(std::int64_t t_ns) {
  if (!started_) {
    started_ = true;
    const auto first = first_multiple_at_or_after(t_ns, period_ns_);
    exhausted_ = !first;
    next_ = first.value_or(0);
    return;
  }
  if (exhausted_) return;
  std::int64_t gap = 0;
  if (__builtin_sub_overflow(t_ns, next_, &gap) || gap > kMaxTickGapNs) {
    // Overflow means t_ns is far ahead of next_ (t ≫ next): a gap as well.
    if (t_ns > next_) {
      const auto restart = first_multiple_at_or_after(t_ns, period_ns_);
      exhausted_ = !restart;
      next_ = restart.value_or(0);
      ++jumps_;
    }
  }
}

std::optional<std::int64_t> OutputClock::take() {
  const std::int64_t t = next_;
  last_ = t;
  if (__builtin_add_overflow(next_, period_ns_, &next_)) exhausted_ = true;
  return t;
}

std::optional<std::int64_t> OutputClock::next_before(std::int64_t t_ns) {
  see(t_ns);
  if (exhausted_ || next_ >= t_ns) return std::nullopt;
  return take();
}

std::optional<std::int64_t> OutputClock::next_through(std::int64_t t_ns) {
  see(t_ns);
  if (exhausted_ || next_ > t_ns) return std::nullopt;
  return take();
}

}  // namespace demtrack
