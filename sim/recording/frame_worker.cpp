#include "sim/recording/frame_worker.hpp"

#include <pthread.h>

#include <utility>

namespace demtrack::sim {

FrameWorker::FrameWorker(fusion::FrameAssembler& assembler, Pipeline::FrameCallback on_frame,
                         std::size_t capacity)
    : assembler_(assembler), on_frame_(std::move(on_frame)), ring_(capacity == 0 ? 1 : capacity) {
  thread_ = std::thread([this] { run(); });
}

FrameWorker::~FrameWorker() { finish(); }

fusion::FrameInputs& FrameWorker::slot() {
  const std::uint64_t tail = tail_.load(std::memory_order_relaxed) & ~kClosing;
  for (;;) {
    const std::uint64_t head = head_.load(std::memory_order_acquire);
    if (tail - head < ring_.size()) return ring_[tail % ring_.size()];
    wake_worker();  // it may sleep on frames not yet announced
    head_.wait(head, std::memory_order_acquire);
  }
}

void FrameWorker::commit() {
  tail_.fetch_add(1, std::memory_order_release);
  if (++unannounced_ >= kWakeBatch) wake_worker();
}

void FrameWorker::wake_worker() {
  unannounced_ = 0;
  tail_.notify_one();
}

void FrameWorker::finish() {
  if (!thread_.joinable()) return;
  tail_.fetch_or(kClosing, std::memory_order_release);
  wake_worker();
  thread_.join();
}

void FrameWorker::run() {
  pthread_setname_np(pthread_self(), "dt-frames");  // for top -H, perf and gdb
  std::uint64_t head = 0;
  for (;;) {
    const std::uint64_t tail = tail_.load(std::memory_order_acquire);
    if ((tail & ~kClosing) == head) {
      if (tail & kClosing) return;
      head_.notify_one();  // a producer waiting for space must not wait on an idle worker
      tail_.wait(tail, std::memory_order_acquire);
      continue;
    }
    const fusion::Frame& f = assembler_.assemble(ring_[head % ring_.size()]);
    if (on_frame_) on_frame_(f);
    head_.store(++head, std::memory_order_release);
    // Batched like the producer's wakes: a full ring frees kWakeBatch
    // slots per wake instead of one, so the two threads do not take turns
    // frame by frame.
    if (head % kWakeBatch == 0) head_.notify_one();
  }
}

}  // namespace demtrack::sim
