// A bounded multi-producer/multi-consumer queue between reader threads and
// the pipeline. When full, push() drops the *oldest* item (fresh tracking
// data is worth more than stale) and counts it; it never blocks the
// reader. The counters are read without the lock: a status reader never
// waits for a consumer that was descheduled while holding it.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <optional>
#include <utility>
#include <vector>

namespace demtrack::drivers {

template <typename T>
class BoundedQueue {
 public:
  /// `capacity` >= 1 (0 is treated as 1).
  explicit BoundedQueue(std::size_t capacity) : ring_(capacity == 0 ? 1 : capacity) {}

  /// Adds an item; returns true if an older item was dropped to make room.
  bool push(T item) { return push_evicting(std::move(item)).has_value(); }

  /// Adds an item; returns the oldest one when it was dropped to make room
  /// (so the caller can say whose it was), nullopt otherwise.
  std::optional<T> push_evicting(T item) {
    std::optional<T> evicted;
    {
      std::lock_guard lock(mutex_);
      if (size_ == ring_.size()) {
        evicted.emplace(std::move(ring_[head_]));
        head_ = (head_ + 1) % ring_.size();
        --size_;
        dropped_.fetch_add(1, std::memory_order_relaxed);
      }
      ring_[(head_ + size_) % ring_.size()] = std::move(item);
      ++size_;
      pushed_.fetch_add(1, std::memory_order_relaxed);
    }
    ready_.notify_one();
    return evicted;
  }

  /// Removes the oldest item if there is one.
  std::optional<T> try_pop() {
    std::lock_guard lock(mutex_);
    return pop_locked();
  }

  /// Waits up to `timeout` for an item (or until close()).
  std::optional<T> pop_for(std::chrono::nanoseconds timeout) {
    std::unique_lock lock(mutex_);
    ready_.wait_for(lock, timeout, [&] { return size_ > 0 || closed_; });
    return pop_locked();
  }

  /// Wakes all waiters; later pops still drain what is left.
  void close() {
    {
      std::lock_guard lock(mutex_);
      closed_ = true;
    }
    ready_.notify_all();
  }

  std::size_t size() const {
    std::lock_guard lock(mutex_);
    return size_;
  }
  std::size_t capacity() const { return ring_.size(); }
  /// Items dropped (oldest-first) because the queue was full.
  std::uint64_t dropped() const { return dropped_.load(std::memory_order_relaxed); }
  std::uint64_t pushed() const { return pushed_.load(std::memory_order_relaxed); }

 private:
  std::optional<T> pop_locked() {
    if (size_ == 0) return std::nullopt;
    std::optional<T> out(std::move(ring_[head_]));
    head_ = (head_ + 1) % ring_.size();
    --size_;
    return out;
  }

  mutable std::mutex mutex_;
  std::condition_variable ready_;
  std::vector<T> ring_;
  std::size_t head_ = 0;
  std::size_t size_ = 0;
  // Written under mutex_, read without it.
  std::atomic<std::uint64_t> dropped_{0};
  std::atomic<std::uint64_t> pushed_{0};
  bool closed_ = false;
};

}  // namespace demtrack::drivers
