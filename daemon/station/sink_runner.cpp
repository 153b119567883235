#include "daemon/station/sink_runner.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <utility>

#include "daemon/process/thread_priority.hpp"
#include "drivers/transport.hpp"

namespace demtrack::daemon {

namespace {
// How long the thread sleeps in an empty queue before it looks for flush
// and stop requests: bounds flush() latency when no frames arrive.
constexpr auto kIdleWait = std::chrono::milliseconds(5);
}  // namespace

SinkRunner::SinkRunner(std::unique_ptr<FrameSink> sink, std::size_t capacity, int realtime_priority,
                       bool allow_inline)
    : sink_(std::move(sink)),
      queue_(capacity),
      realtime_priority_(realtime_priority),
      inline_(allow_inline && sink_->never_waits()) {
  if (!inline_) thread_ = std::thread([this] { run(); });
}

SinkRunner::~SinkRunner() { stop(); }

bool SinkRunner::offer(FramePtr frame) {
  if (stopping_.load(std::memory_order_relaxed) || !frame) return true;
  offered_.fetch_add(1, std::memory_order_relaxed);
  if (inline_) {
    // Uncontended but for a flush() or stop() from another thread.
    std::lock_guard lock(inline_mutex_);
    if (stopping_.load(std::memory_order_relaxed)) return true;
    sink_->write(*frame);
    written_.fetch_add(1, std::memory_order_relaxed);
    return true;
  }
  return !queue_.push(std::move(frame));
}

void SinkRunner::flush() {
  if (inline_) {
    std::lock_guard lock(inline_mutex_);
    if (!stopping_.load()) sink_->flush();
    return;
  }
  std::unique_lock lock(flush_mutex_);
  if (finished_) return;
  const std::uint64_t wanted = ++flush_requested_;
  flush_done_cv_.wait(lock, [&] { return flush_completed_ >= wanted || finished_; });
}

void SinkRunner::stop() {
  // Called by the runner's owner only (not concurrently with itself).
  if (inline_) {
    std::lock_guard lock(inline_mutex_);
    if (!stopping_.exchange(true)) sink_->flush();
    return;
  }
  stopping_.store(true);
  queue_.close();
  if (thread_.joinable()) thread_.join();
  std::lock_guard lock(flush_mutex_);
  finished_ = true;
  flush_done_cv_.notify_all();
}

void SinkRunner::run() {
  if (realtime_priority_ > 0) {
    if (auto why = make_this_thread_realtime(realtime_priority_))
      spdlog::warn("output {}: {}", sink_->name(), *why);
  }
  for (;;) {
    if (auto frame = queue_.pop_for(kIdleWait)) {
      const std::int64_t max_age = max_age_ns_.load(std::memory_order_relaxed);
      if (max_age > 0 && drivers::monotonic_ns() - (*frame)->t_ns > max_age) {
        stale_.fetch_add(1, std::memory_order_relaxed);
        continue;
      }
      sink_->write(**frame);
      written_.fetch_add(1, std::memory_order_relaxed);
      continue;
    }
    // The queue is empty: serve flush requests, then leave if stopping.
    // The request is read before the queue is checked again, so a frame
    // offered before flush() was called is always written first.
    std::uint64_t requested = 0;
    {
      std::lock_guard lock(flush_mutex_);
      requested = flush_requested_;
    }
    const bool stopping = stopping_.load();
    if (queue_.size() != 0) continue;
    bool pending = false;
    {
      std::lock_guard lock(flush_mutex_);
      pending = flush_completed_ < requested;
    }
    if (pending || stopping) {
      sink_->flush();
      std::lock_guard lock(flush_mutex_);
      flush_completed_ = requested;
      flush_done_cv_.notify_all();
    }
    if (stopping) return;
  }
}

OutputStatus SinkRunner::status() const {
  const SinkStats s = sink_->stats();
  OutputStatus out;
  out.name = sink_->name();
  out.frames = s.frames;
  out.dropped = queue_.dropped();
  out.errors = s.errors;
  out.last_error = s.last_error;
  out.refused = s.refused;
  out.receiver = s.not_listening ? "not listening" : "";
  out.stale = stale_.load();
  return out;
}

}  // namespace demtrack::daemon
