// Frame assembly on a second thread, for replay as fast as possible: the
// replaying thread decodes packets and runs the orientation filters, and
// at each output tick hands the sampled tracker values (FrameInputs) to
// this worker through a bounded single-producer single-consumer ring; the
// worker assembles the frames (joint limits, DEM poses and rates, forward
// kinematics) in tick order and calls the frame callback. On two cores the
// two halves overlap. Frames are bit-identical to inline assembly: the
// assembler sees the same inputs in the same order.
//
// The callback runs on the worker thread, one frame at a time, in order.
// finish() (or the destructor) waits for every committed frame.
#pragma once

#include <atomic>
#include <cstdint>
#include <thread>
#include <vector>

#include "devices/pipeline/pipeline.hpp"
#include "sim/recording/event_count.hpp"

namespace demtrack::sim {

class FrameWorker final : public FrameInputsReceiver {
 public:
  /// `assembler` (the pipeline fuser's) is used only by the worker until
  /// finish(); `capacity` frames may wait in the ring.
  FrameWorker(fusion::FrameAssembler& assembler, Pipeline::FrameCallback on_frame,
              std::size_t capacity = 64);
  ~FrameWorker() override;  ///< finish()
  FrameWorker(const FrameWorker&) = delete;
  FrameWorker& operator=(const FrameWorker&) = delete;

  /// Waits while the ring is full.
  fusion::FrameInputs& slot() override;
  void commit() override;
  /// Delivers every committed frame, then stops the thread. Idempotent.
  void finish();
  /// Futex wakes of the worker and of the producer so far (for tests and benchmarks).
  std::uint64_t wakes() const { return worker_wake_.wakes() + producer_wake_.wakes(); }

 private:
  void run();
  /// Frames committed, without the closing bit.
  std::uint64_t committed() const { return tail_.load(std::memory_order_seq_cst) & ~kClosing; }

  // tail_: frames committed, with kClosing set by finish().
  static constexpr std::uint64_t kClosing = std::uint64_t{1} << 63;
  // A sleeping worker is woken when this many frames wait (each wake is a
  // futex call and a context switch, as costly as assembling a frame),
  // when the ring is full, and at finish(); a producer sleeping on a full
  // ring likewise when this many slots are free. Frames wait a little,
  // nothing else changes. At most the ring's size.
  static constexpr std::size_t kWakeBatch = 32;
  const std::size_t batch_;

  fusion::FrameAssembler& assembler_;
  Pipeline::FrameCallback on_frame_;
  std::vector<fusion::FrameInputs> ring_;
  std::atomic<std::uint64_t> head_{0};  ///< frames assembled
  std::atomic<std::uint64_t> tail_{0};
  EventCount worker_wake_;    ///< the worker sleeps here on an empty ring
  EventCount producer_wake_;  ///< the producer sleeps here on a full ring
  std::thread thread_;
};

}  // namespace demtrack::sim
