// A wake-up signal for one sleeping thread, without spinning: an event
// count over a Linux futex. The frame worker's two threads use one each
// (sim/recording/frame_worker.hpp): the one that runs out of work sleeps
// here, the other wakes it once enough work is ready.
//
// Why not std::atomic::wait: libstdc++ spins on it with sched_yield before
// it sleeps, and its notify takes a futex call whether or not anyone
// waits; a replay as fast as possible made some 35,000 sched_yield and
// 120,000 futex calls an hour of recording that way. Here a notify with no
// sleeper is a load, and a waiter sleeps at once.
//
// Protocol (no lost wake-up): the waiter calls prepare_wait(), checks its
// condition again, and either cancel_wait()s (it holds) or wait()s with
// the epoch prepare_wait() returned. The notifier first publishes what
// changes the condition (a seq_cst store or read-modify-write), then
// checks waiting() and calls notify(). One waiter at a time.
#pragma once

#include <atomic>
#include <cstdint>

namespace demtrack::sim {

class EventCount {
 public:
  /// Marks the caller as about to sleep; returns the epoch to wait() on.
  std::uint32_t prepare_wait() {
    waiting_.store(true, std::memory_order_seq_cst);
    return epoch_.load(std::memory_order_seq_cst);
  }
  /// The condition held after all: not sleeping.
  void cancel_wait() { waiting_.store(false, std::memory_order_relaxed); }
  /// Sleeps until a notify() after the prepare_wait() that gave `epoch`
  /// (at once if one came already). May also return spuriously: callers
  /// check their condition in a loop.
  void wait(std::uint32_t epoch);
  /// True between a prepare_wait() and the notify() or cancel_wait() after it.
  bool waiting() const { return waiting_.load(std::memory_order_seq_cst); }
  /// Wakes the waiter, if there is one (a futex call only then).
  void notify();
  /// Futex wake calls made so far (for tests and benchmarks).
  std::uint64_t wakes() const { return wakes_.load(std::memory_order_relaxed); }

 private:
  std::atomic<std::uint32_t> epoch_{0};
  std::atomic<bool> waiting_{false};
  std::atomic<std::uint64_t> wakes_{0};
};

}  // namespace demtrack::sim
