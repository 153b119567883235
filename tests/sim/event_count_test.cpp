// EventCount (sim/recording/event_count.hpp): no lost wake-up, no futex
// call without a sleeper.
#include "sim/recording/event_count.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cstdint>
#include <thread>

namespace demtrack::sim {
namespace {

TEST(EventCount, NotifyWithoutWaiterMakesNoWake) {
  EventCount e;
  e.notify();
  e.notify();
  EXPECT_EQ(e.wakes(), 0U);
  EXPECT_FALSE(e.waiting());
}

TEST(EventCount, NotifyAfterPrepareMakesWaitReturnAtOnce) {
  EventCount e;
  const std::uint32_t epoch = e.prepare_wait();
  EXPECT_TRUE(e.waiting());
  e.notify();  // before the wait: the wait must not sleep
  EXPECT_FALSE(e.waiting());
  e.wait(epoch);
  EXPECT_EQ(e.wakes(), 1U);
}

TEST(EventCount, CancelledWaitTakesNoWake) {
  EventCount e;
  (void)e.prepare_wait();
  e.cancel_wait();
  e.notify();
  EXPECT_EQ(e.wakes(), 0U);
}

// Two threads hand a counter back and forth through two event counts, as
// the frame worker's producer and worker do: every hand-over must arrive
// (a lost wake-up would hang the test, which ctest's timeout reports).
TEST(EventCount, PingPongLosesNoWakeUp) {
  constexpr std::uint64_t kRounds = 20'000;
  std::atomic<std::uint64_t> turn{0};  // even: main's turn, odd: the helper's
  EventCount to_helper, to_main;
  const auto wait_for = [](std::atomic<std::uint64_t>& t, std::uint64_t parity, EventCount& e) {
    for (;;) {
      if (t.load(std::memory_order_seq_cst) % 2 == parity) return;
      const std::uint32_t epoch = e.prepare_wait();
      if (t.load(std::memory_order_seq_cst) % 2 == parity) {
        e.cancel_wait();
        return;
      }
      e.wait(epoch);
    }
  };
  std::thread helper([&] {
    for (std::uint64_t i = 0; i < kRounds; ++i) {
      wait_for(turn, 1, to_helper);
      turn.fetch_add(1, std::memory_order_seq_cst);
      if (to_main.waiting()) to_main.notify();
    }
  });
  for (std::uint64_t i = 0; i < kRounds; ++i) {
    wait_for(turn, 0, to_main);
    turn.fetch_add(1, std::memory_order_seq_cst);
    if (to_helper.waiting()) to_helper.notify();
  }
  helper.join();
  EXPECT_EQ(turn.load(), 2 * kRounds);
  // Each wake belongs to one sleeper; never more wakes than hand-overs.
  EXPECT_LE(to_main.wakes() + to_helper.wakes(), 2 * kRounds);
}

}  // namespace
}  // namespace demtrack::sim
