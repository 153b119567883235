#include "sim/recording/event_count.hpp"

#include <linux/futex.h>
#include <sys/syscall.h>
#include <unistd.h>

namespace demtrack::sim {

namespace {

// The futex word is the atomic's value: std::atomic<std::uint32_t> is
// lock-free and holds exactly its 32 bits (static_assert below).
static_assert(sizeof(std::atomic<std::uint32_t>) == sizeof(std::uint32_t));
static_assert(std::atomic<std::uint32_t>::is_always_lock_free);

std::uint32_t* word(std::atomic<std::uint32_t>& a) {
  return reinterpret_cast<std::uint32_t*>(
      &a);  // NOLINT(cppcoreguidelines-pro-type-reinterpret-cast)
}

}  // namespace

void EventCount::wait(std::uint32_t epoch) {
  // EAGAIN: the epoch moved on before the call (a notify came); EINTR: a
  // signal. Either way the caller checks its condition again.
  if (epoch_.load(std::memory_order_seq_cst) == epoch)
    (void)syscall(SYS_futex, word(epoch_), FUTEX_WAIT_PRIVATE, epoch, nullptr, nullptr, 0);
  waiting_.store(false, std::memory_order_relaxed);
}

void EventCount::notify() {
  if (!waiting_.exchange(false, std::memory_order_seq_cst)) return;
  epoch_.fetch_add(1, std::memory_order_seq_cst);
  wakes_.fetch_add(1, std::memory_order_relaxed);
  (void)syscall(SYS_futex, word(epoch_), FUTEX_WAKE_PRIVATE, 1, nullptr, nullptr, 0);
}

}  // namespace demtrack::sim
