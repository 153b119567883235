#include "sim/recording/frame_worker.hpp"

#include <pthread.h>

#include <algorithm>
#include <utility>

namespace demtrack::sim {

FrameWorker::FrameWorker(fusion::FrameAssembler& assembler, Pipeline::FrameCallback on_frame,
                         std::size_t capacity)
    : batch_(std::min(kWakeBatch, capacity == 0 ? std::size_t{1} : capacity)),
      assembler_(assembler),
      on_frame_(std::move(on_frame)),
      ring_(capacity == 0 ? 1 : capacity) {
  thread_ = std::thread([this] { run(); });
}

FrameWorker::~FrameWorker() { finish(); }

fusion::FrameInputs& FrameWorker::slot() {
  const std::uint64_t tail = tail_.load(std::memory_order_relaxed) & ~kClosing;
  for (;;) {
    if (tail - head_.load(std::memory_order_seq_cst) < ring_.size())
      return ring_[tail % ring_.size()];
    // Full: the worker may sleep on fewer than a batch of frames; wake it
    // before sleeping until it has freed a batch of slots.
    worker_wake_.notify();
    const std::uint32_t epoch = producer_wake_.prepare_wait();
    if (tail - head_.load(std::memory_order_seq_cst) < ring_.size()) {
      producer_wake_.cancel_wait();
    } else {
      producer_wake_.wait(epoch);
    }
  }
}

void FrameWorker::commit() {
  const std::uint64_t tail = (tail_.fetch_add(1, std::memory_order_seq_cst) & ~kClosing) + 1;
  if (worker_wake_.waiting() && tail - head_.load(std::memory_order_relaxed) >= batch_)
    worker_wake_.notify();
}

void FrameWorker::finish() {
  if (!thread_.joinable()) return;
  tail_.fetch_or(kClosing, std::memory_order_seq_cst);
  worker_wake_.notify();
  thread_.join();
}

void FrameWorker::run() {
  pthread_setname_np(pthread_self(), "dt-frames");  // for top -H, perf and gdb
  std::uint64_t head = 0;
  for (;;) {
    if (committed() == head) {
      // Empty: sleep until a batch is ready (or the end), unless frames
      // came meanwhile. A producer waiting on this ring has room now.
      const std::uint32_t epoch = worker_wake_.prepare_wait();
      const std::uint64_t tail = tail_.load(std::memory_order_seq_cst);
      if ((tail & ~kClosing) != head) {
        worker_wake_.cancel_wait();
      } else if ((tail & kClosing) != 0) {
        worker_wake_.cancel_wait();
        return;
      } else {
        producer_wake_.notify();
        worker_wake_.wait(epoch);
      }
      continue;
    }
    const fusion::Frame& f = assembler_.assemble(ring_[head % ring_.size()]);
    if (on_frame_) on_frame_(f);
    head_.store(++head, std::memory_order_seq_cst);
    // A full ring frees a batch of slots per wake, not one, so the two
    // threads do not take turns frame by frame.
    if (producer_wake_.waiting() &&
        ring_.size() - (tail_.load(std::memory_order_relaxed) & ~kClosing) + head >= batch_)
      producer_wake_.notify();
  }
}

}  // namespace demtrack::sim
