// OutputClock: the tick rule of devices/pipeline/pipeline.hpp as arithmetic.
#include <gtest/gtest.h>

#include <limits>
#include <vector>

#include "devices/pipeline/pipeline_clock.hpp"

namespace demtrack {
namespace {

std::vector<std::int64_t> before(OutputClock& c, std::int64_t t) {
  std::vector<std::int64_t> v;
  while (const auto x = c.next_before(t)) v.push_back(*x);
  return v;
}
std::vector<std::int64_t> through(OutputClock& c, std::int64_t t) {
  std::vector<std::int64_t> v;
  while (const auto x = c.next_through(t)) v.push_back(*x);
  return v;
}
using V = std::vector<std::int64_t>;

TEST(OutputClock, FirstMultiple) {
  EXPECT_EQ(first_multiple_at_or_after(0, 10), 0);
  EXPECT_EQ(first_multiple_at_or_after(1, 10), 10);
  EXPECT_EQ(first_multiple_at_or_after(10, 10), 10);
  EXPECT_EQ(first_multiple_at_or_after(11, 10), 20);
  EXPECT_EQ(first_multiple_at_or_after(-1, 10), 0);
  EXPECT_EQ(first_multiple_at_or_after(-10, 10), -10);
  EXPECT_EQ(first_multiple_at_or_after(-11, 10), -10);
  EXPECT_EQ(first_multiple_at_or_after(std::numeric_limits<std::int64_t>::max(), 10), std::nullopt);
}

TEST(OutputClock, PacketsEmitTicksStrictlyBefore) {
  OutputClock c(10);
  EXPECT_EQ(before(c, 25), V{});  // first tick 30: nothing before 25
  EXPECT_EQ(c.pending_tick(), 30);
  EXPECT_EQ(before(c, 30), V{});  // T < t: 30 is not before 30
  EXPECT_EQ(before(c, 31), V{30});
  EXPECT_EQ(before(c, 61), (V{40, 50, 60}));
  EXPECT_EQ(before(c, 55), V{});  // late: nothing again
  EXPECT_EQ(c.last_tick(), 60);
}

TEST(OutputClock, AdvanceEmitsTicksAtOrBefore) {
  OutputClock c(10);
  EXPECT_EQ(through(c, 20), V{20});  // starts at a multiple: emitted at once
  EXPECT_EQ(through(c, 20), V{});
  EXPECT_EQ(through(c, 49), (V{30, 40}));
  EXPECT_EQ(through(c, 50), V{50});
  EXPECT_EQ(before(c, 60), V{});
  EXPECT_EQ(before(c, 61), V{60});
}

TEST(OutputClock, NegativeTimes) {
  OutputClock c(10);
  EXPECT_EQ(through(c, -25), V{});
  EXPECT_EQ(through(c, 5), (V{-20, -10, 0}));
}

TEST(OutputClock, GapLongerThanTheLimitRestartsTheClock) {
  const std::int64_t p = 1'000'000'000;  // 1 s
  OutputClock c(p);
  EXPECT_EQ(through(c, 0), V{0});
  // Exactly the limit past the pending tick (1 s) is still filled.
  const V filled = before(c, p + kMaxTickGapNs);
  EXPECT_EQ(filled.size(), static_cast<std::size_t>(kMaxTickGapNs / p));
  EXPECT_EQ(c.jumps(), 0U);
  const std::int64_t far = c.pending_tick().value() + kMaxTickGapNs + 5;
  EXPECT_EQ(before(c, far), V{});  // restarted at the first multiple at/after `far`
  EXPECT_EQ(c.jumps(), 1U);
  EXPECT_EQ(c.pending_tick(), first_multiple_at_or_after(far, p));
  // A time near the end of int64 restarts too, but then no tick fits any more.
  EXPECT_EQ(before(c, std::numeric_limits<std::int64_t>::max()), V{});
  EXPECT_EQ(c.jumps(), 2U);
  EXPECT_EQ(through(c, std::numeric_limits<std::int64_t>::max()), V{});
}

}  // namespace
}  // namespace demtrack
