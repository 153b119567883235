// One output's own thread: a bounded drop-oldest queue in front of a
// FrameSink, so the pipeline thread hands a frame over in O(1) and never
// waits for the network or the disk. A slow sink loses its oldest frames
// (counted in dropped()), never the pipeline's time.
//
// A sink that never waits (FrameSink::never_waits(): non-blocking datagram
// outputs) gets no thread: offer() writes it at once on the caller's
// thread, which takes the hand-over (waking another thread, often on
// another CPU) out of the output's latency; its cost on the pipeline
// thread is the encoding and the send calls (bench/daemon/output_bench,
// latency_bench).
//
// Stale frames are dropped, not replayed: with a maximum age set
// (set_max_age_ns), the thread skips a frame whose time is more than that
// behind CLOCK_MONOTONIC when its turn comes, and counts it (stale()), so
// a sink that fell behind resumes at the present instead of sending the
// past at high speed.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <thread>

#include "daemon/outputs/frame_sink.hpp"
#include "daemon/status/station_status.hpp"
#include "drivers/bounded_queue.hpp"
#include "fusion/frame.hpp"

namespace demtrack::daemon {

class SinkRunner {
 public:
  /// Frames are shared between all runners (one copy per frame, not per
  /// sink); they are immutable once offered.
  using FramePtr = std::shared_ptr<const fusion::Frame>;

  /// Starts the sink's thread. `capacity` frames wait at most (>= 1).
  /// `realtime_priority` > 0 runs the thread under SCHED_FIFO
  /// (daemon/process/thread_priority.hpp); when that is not permitted the thread
  /// runs normally and a warning names the reason.
  ///
  /// `allow_inline` false: a thread even for a sink that never waits (for
  /// comparison in benchmarks).
  explicit SinkRunner(std::unique_ptr<FrameSink> sink, std::size_t capacity = 256,
                      int realtime_priority = 0, bool allow_inline = true);
  ~SinkRunner();  ///< stop()
  SinkRunner(const SinkRunner&) = delete;
  SinkRunner& operator=(const SinkRunner&) = delete;

  /// Never blocks: queues the frame, dropping the oldest waiting one when
  /// full (or, inline(), writes it now). Returns false if a frame was
  /// dropped. Ignored after stop(). One offering thread at a time.
  bool offer(FramePtr frame);
  /// True when the sink is written on the offering thread (see above).
  bool is_inline() const { return inline_; }
  /// Passed to the sink at once (FrameSink::set_calibration_phase takes
  /// any thread); not queued behind the frames.
  void set_calibration_phase(CalibrationPhase phase) { sink_->set_calibration_phase(phase); }

  /// Waits until every frame offered before the call was written, then
  /// calls the sink's flush(). Not for the pipeline thread.
  void flush();

  /// Writes what is queued, flushes the sink and joins the thread.
  /// Idempotent.
  void stop();

  /// > 0: frames older than this (ns, frame t_ns behind CLOCK_MONOTONIC)
  /// when the thread takes them are skipped and counted in stale(); 0 (the
  /// default, and for virtual clocks) writes every frame. Any thread.
  void set_max_age_ns(std::int64_t max_age_ns) { max_age_ns_.store(max_age_ns); }
  /// A frame the offering thread found stale and did not offer: counted
  /// here too, so stale() is everything this output did not send for age.
  void note_stale() { stale_.fetch_add(1, std::memory_order_relaxed); }

  const FrameSink& sink() const { return *sink_; }
  std::uint64_t stale() const { return stale_.load(); }
  std::uint64_t offered() const { return offered_.load(); }
  std::uint64_t dropped() const { return queue_.dropped(); }
  std::uint64_t written() const { return written_.load(); }
  /// For StationStatus::outputs: the sink's own counters plus the drops.
  OutputStatus status() const;

 private:
  void run();

  std::unique_ptr<FrameSink> sink_;
  drivers::BoundedQueue<FramePtr> queue_;
  std::atomic<std::uint64_t> offered_{0};
  std::atomic<std::uint64_t> written_{0};
  std::atomic<std::uint64_t> stale_{0};
  std::atomic<std::int64_t> max_age_ns_{0};
  std::atomic<bool> stopping_{false};
  int realtime_priority_ = 0;
  bool inline_ = false;
  std::mutex inline_mutex_;  // inline: offer() against flush() and stop()

  // flush(): the caller asks for generation N, the thread reports each
  // generation it completed once the queue was empty.
  std::mutex flush_mutex_;
  std::condition_variable flush_done_cv_;
  std::uint64_t flush_requested_ = 0;
  std::uint64_t flush_completed_ = 0;
  bool finished_ = false;  // the thread has exited; flush() returns at once

  std::thread thread_;
};

}  // namespace demtrack::daemon
