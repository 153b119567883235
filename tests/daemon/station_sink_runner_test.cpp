// SinkRunner: frames reach the sink in order on its own thread, a slow
// sink loses its oldest frames (counted) without ever blocking offer(),
// flush() and stop() write everything queued first; a sink that never
// waits is written on the offering thread.
#include "daemon/station/sink_runner.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <thread>
#include <vector>

namespace demtrack::daemon {
namespace {

// A sink that records frame sequence numbers and can be held shut, so
// the test decides exactly when it drains (no sleeps, no timing).
class GateSink : public FrameSink {
 public:
  std::string name() const override { return "gate"; }
  void write(const fusion::Frame& frame) override {
    std::unique_lock lock(mutex_);
    ++entered_;
    entered_cv_.notify_all();
    open_cv_.wait(lock, [&] { return open_; });
    seqs_.push_back(frame.seq);
    ++stats_.frames;
  }
  void flush() override {
    std::lock_guard lock(mutex_);
    ++flushes_;
    flushed_at_.push_back(seqs_.size());
  }
  SinkStats stats() const override {
    std::lock_guard lock(mutex_);
    return stats_;
  }
  void set_open(bool open) {
    {
      std::lock_guard lock(mutex_);
      open_ = open;
    }
    open_cv_.notify_all();
  }
  std::vector<std::uint64_t> seqs() const {
    std::lock_guard lock(mutex_);
    return seqs_;
  }
  int flushes() const {
    std::lock_guard lock(mutex_);
    return flushes_;
  }
  std::vector<std::size_t> flushed_at() const {
    std::lock_guard lock(mutex_);
    return flushed_at_;
  }
  // Blocks until the sink thread has entered write() `n` times.
  void wait_entered(std::size_t n) {
    std::unique_lock lock(mutex_);
    entered_cv_.wait(lock, [&] { return entered_ >= n; });
  }

 private:
  mutable std::mutex mutex_;
  std::condition_variable open_cv_;
  std::condition_variable entered_cv_;
  std::size_t entered_ = 0;
  bool open_ = true;
  std::vector<std::uint64_t> seqs_;
  std::vector<std::size_t> flushed_at_;
  int flushes_ = 0;
  SinkStats stats_;
};

SinkRunner::FramePtr frame(std::uint64_t seq) {
  auto f = std::make_shared<fusion::Frame>();
  f->seq = seq;
  f->t_ns = static_cast<std::int64_t>(seq) * 1'000'000;
  return f;
}

TEST(SinkRunner, WritesEveryFrameInOrderAndFlushesAfterThem) {
  auto sink = std::make_unique<GateSink>();
  GateSink* s = sink.get();
  SinkRunner runner(std::move(sink), 64);
  for (std::uint64_t i = 1; i <= 50; ++i) EXPECT_TRUE(runner.offer(frame(i)));
  runner.flush();
  std::vector<std::uint64_t> expected;
  for (std::uint64_t i = 1; i <= 50; ++i) expected.push_back(i);
  EXPECT_EQ(s->seqs(), expected);
  ASSERT_EQ(s->flushed_at().size(), 1U);
  EXPECT_EQ(s->flushed_at()[0], 50U);  // the flush came after all 50 writes
  EXPECT_EQ(runner.dropped(), 0U);
  EXPECT_EQ(runner.written(), 50U);
  const OutputStatus st = runner.status();
  EXPECT_EQ(st.name, "gate");
  EXPECT_EQ(st.frames, 50U);
  EXPECT_EQ(st.dropped, 0U);
}

TEST(SinkRunner, StalledSinkDropsOldestFramesWithoutBlockingOffer) {
  auto sink = std::make_unique<GateSink>();
  GateSink* s = sink.get();
  s->set_open(false);
  SinkRunner runner(std::move(sink), 4);
  // Frame 1 is taken by the sink thread, which then waits at the gate:
  // from then on the queue holds exactly what is offered below.
  runner.offer(frame(1));
  s->wait_entered(1);
  int dropped_offers = 0;
  for (std::uint64_t i = 2; i <= 20; ++i) {
    if (!runner.offer(frame(i))) ++dropped_offers;
  }
  // 19 offered into a queue of 4 while the sink is stuck: 15 dropped.
  EXPECT_EQ(dropped_offers, 15);
  EXPECT_EQ(runner.dropped(), 15U);
  s->set_open(true);
  runner.stop();
  // The sink saw frame 1 and then the newest four.
  EXPECT_EQ(s->seqs(), (std::vector<std::uint64_t>{1, 17, 18, 19, 20}));
  EXPECT_EQ(runner.status().dropped, 15U);
  EXPECT_EQ(s->flushes(), 1);  // stop() flushes
}

TEST(SinkRunner, StopWritesWhatIsQueuedAndIgnoresLaterOffers) {
  auto sink = std::make_unique<GateSink>();
  GateSink* s = sink.get();
  SinkRunner runner(std::move(sink), 128);
  for (std::uint64_t i = 1; i <= 100; ++i) runner.offer(frame(i));
  runner.stop();
  EXPECT_EQ(s->seqs().size(), 100U);
  EXPECT_EQ(s->seqs().back(), 100U);
  runner.offer(frame(101));
  runner.flush();  // returns at once after stop
  EXPECT_EQ(s->seqs().size(), 100U);
  runner.stop();  // idempotent
}

// A sink that never waits, noting the thread of each write.
class InlineSink : public FrameSink {
 public:
  explicit InlineSink(bool waits_never) : never_waits_(waits_never) {}
  std::string name() const override { return "inline"; }
  void write(const fusion::Frame& frame) override {
    std::lock_guard lock(mutex_);
    seqs_.push_back(frame.seq);
    threads_.push_back(std::this_thread::get_id());
  }
  bool never_waits() const override { return never_waits_; }
  void flush() override {
    std::lock_guard lock(mutex_);
    ++flushes_;
  }
  SinkStats stats() const override { return {}; }
  std::vector<std::uint64_t> seqs() const {
    std::lock_guard lock(mutex_);
    return seqs_;
  }
  std::vector<std::thread::id> threads() const {
    std::lock_guard lock(mutex_);
    return threads_;
  }
  int flushes() const {
    std::lock_guard lock(mutex_);
    return flushes_;
  }

 private:
  const bool never_waits_;
  mutable std::mutex mutex_;
  std::vector<std::uint64_t> seqs_;
  std::vector<std::thread::id> threads_;
  int flushes_ = 0;
};

TEST(SinkRunner, ASinkThatNeverWaitsIsWrittenOnTheOfferingThread) {
  auto sink = std::make_unique<InlineSink>(true);
  InlineSink* probe = sink.get();
  SinkRunner runner(std::move(sink));
  EXPECT_TRUE(runner.is_inline());
  for (std::uint64_t i = 0; i < 5; ++i) EXPECT_TRUE(runner.offer(frame(i)));
  // Written before offer() returned: no flush or wait needed.
  EXPECT_EQ(probe->seqs(), (std::vector<std::uint64_t>{0, 1, 2, 3, 4}));
  for (const auto id : probe->threads()) EXPECT_EQ(id, std::this_thread::get_id());
  EXPECT_EQ(runner.written(), 5U);
  EXPECT_EQ(runner.offered(), 5U);
  runner.flush();
  EXPECT_EQ(probe->flushes(), 1);
  runner.stop();
  EXPECT_EQ(probe->flushes(), 2);  // stop() flushes once
  EXPECT_TRUE(runner.offer(frame(5)));
  runner.stop();
  runner.flush();
  EXPECT_EQ(probe->seqs().size(), 5U);  // ignored after stop()
  EXPECT_EQ(probe->flushes(), 2);
  EXPECT_EQ(runner.status().dropped, 0U);
}

TEST(SinkRunner, InlineCanBeRefusedAndASinkThatMayWaitGetsAThread) {
  for (const bool never_waits : {true, false}) {
    auto sink = std::make_unique<InlineSink>(never_waits);
    InlineSink* probe = sink.get();
    SinkRunner runner(std::move(sink), 16, 0, /*allow_inline=*/!never_waits);
    EXPECT_FALSE(runner.is_inline());
    for (std::uint64_t i = 0; i < 3; ++i) runner.offer(frame(i));
    runner.flush();
    EXPECT_EQ(probe->seqs(), (std::vector<std::uint64_t>{0, 1, 2}));
    for (const auto id : probe->threads()) EXPECT_NE(id, std::this_thread::get_id());
  }
}

}  // namespace
}  // namespace demtrack::daemon
