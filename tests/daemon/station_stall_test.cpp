// The pipeline thread of a realtime station stalled (a test hook blocks it,
// as CPU starvation would): the status stays live and says "stalled", the
// packets the full queue dropped are counted per device, and afterwards no
// output gets a frame older than output.max_age_ms — the stream resumes at
// the present and the skipped frames are counted as stale — instead of a
// burst of the past.
//
// No timed assertions: the assertions are on counts and on the frames'
// own timestamps relative to when the stall began and ended.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <numeric>
#include <string>
#include <thread>
#include <vector>

#include "daemon/station/station.hpp"
#include "drivers/transport.hpp"
#include "station_test_support.hpp"

namespace demtrack::daemon {
namespace {

using namespace std::chrono_literals;

// Blocks the pipeline thread in its loop hook while closed.
class Gate {
 public:
  void pass() {
    std::unique_lock lock(mutex_);
    if (!closed_) return;
    entered_ns_ = drivers::monotonic_ns();
    open_cv_.wait(lock, [&] { return !closed_; });
  }
  void close() {
    std::lock_guard lock(mutex_);
    closed_ = true;
  }
  void open() {
    {
      std::lock_guard lock(mutex_);
      closed_ = false;
    }
    open_cv_.notify_all();
  }
  /// When the pipeline thread blocked (0 before).
  std::int64_t entered_ns() {
    std::lock_guard lock(mutex_);
    return entered_ns_;
  }

 private:
  std::mutex mutex_;
  std::condition_variable open_cv_;
  bool closed_ = false;
  std::int64_t entered_ns_ = 0;
};

// Keeps every frame's time; written on its own thread, or inline.
class TimesSink final : public FrameSink {
 public:
  TimesSink(std::string name, bool inline_write) : name_(std::move(name)), inline_(inline_write) {}
  std::string name() const override { return name_; }
  bool never_waits() const override { return inline_; }
  void write(const fusion::Frame& f) override {
    std::lock_guard lock(mutex_);
    times_.push_back(f.t_ns);
  }
  SinkStats stats() const override {
    std::lock_guard lock(mutex_);
    SinkStats s;
    s.frames = times_.size();
    return s;
  }
  std::vector<std::int64_t> times() const {
    std::lock_guard lock(mutex_);
    return times_;
  }

 private:
  std::string name_;
  bool inline_;
  mutable std::mutex mutex_;
  std::vector<std::int64_t> times_;
};

// Polls `done` every 10 ms; false after the guard (a failure, not a measurement).
template <typename F>
bool eventually(F done, std::chrono::seconds guard = 30s) {
  const auto end = std::chrono::steady_clock::now() + guard;
  while (!done()) {
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(10ms);
  }
  return true;
}

const OutputStatus* output(const StationStatus& s, const std::string& name) {
  for (const auto& o : s.outputs)
    if (o.name.rfind(name, 0) == 0) return &o;
  return nullptr;
}

TEST(StationStall, DropsAreCountedNoStaleFrameIsSentAndTheStatusStaysLive) {
  constexpr double kRateHz = 100;
  constexpr std::int64_t kPeriodNs = 10'000'000;
  DaemonConfig config = test::simulated_config(kRateHz, 5);
  test::UdpReceiver vmc_receiver;
  VmcOptions vmc;
  vmc.port = vmc_receiver.port();
  vmc.rate_hz = kRateHz;
  config.vmc.push_back(vmc);
  ASSERT_EQ(config.output_max_age_ns, 100'000'000);  // the documented default

  Gate gate;
  StationOptions options;
  options.packet_queue_capacity = 128;  // the simulated station fills it within a second
  options.pipeline_loop_hook = [&gate] { gate.pass(); };
  // The watchdog pings come from the pipeline thread's own loop.
  std::atomic<std::uint64_t> pings{0};
  options.watchdog_period_ns = 1'000'000;
  options.watchdog_ping = [&pings] { pings.fetch_add(1); };
  std::string error;
  auto station = Station::create(config, std::move(options), error);
  ASSERT_TRUE(station) << error;
  auto threaded = std::make_unique<TimesSink>("threaded", false);
  auto in_line = std::make_unique<TimesSink>("inline", true);
  TimesSink* threaded_sink = threaded.get();
  TimesSink* inline_sink = in_line.get();
  station->add_sink(std::move(threaded));
  station->add_sink(std::move(in_line));
  ASSERT_TRUE(station->start(error)) << error;
  ASSERT_TRUE(eventually([&] { return inline_sink->times().size() >= 20; }));
  EXPECT_EQ(station->status().pipeline_state, "running");

  // Stall, until the status reports it and the packet queue overflowed.
  gate.close();
  ASSERT_TRUE(eventually([&] {
    const StationStatus s = station->status();
    return s.pipeline_state == "stalled" && s.packet_queue_dropped > 0 &&
           s.pipeline_stalled_s > 0.5;
  }));
  // Live: the status moves on while the pipeline thread does not.
  const StationStatus during1 = station->status();
  std::this_thread::sleep_for(50ms);
  const StationStatus during2 = station->status();
  EXPECT_EQ(during2.pipeline_state, "stalled");
  EXPECT_GT(during2.now_ns, during1.now_ns);
  EXPECT_GT(during2.pipeline_stalled_s, during1.pipeline_stalled_s);
  EXPECT_GE(during2.packet_queue_dropped, during1.packet_queue_dropped);
  EXPECT_EQ(during2.packet_queue_capacity, 128U);
  // A hung pipeline thread does not ping: systemd's watchdog restarts it.
  const std::uint64_t pings_stalled = pings.load();
  EXPECT_GT(pings_stalled, 0U);
  std::this_thread::sleep_for(50ms);
  EXPECT_EQ(pings.load(), pings_stalled);

  const std::int64_t stalled_at = gate.entered_ns();
  ASSERT_GT(stalled_at, 0);
  const std::int64_t released_at = drivers::monotonic_ns();
  gate.open();
  // The stream resumes at the present.
  ASSERT_TRUE(eventually([&] {
    const auto t = inline_sink->times();
    return !t.empty() && t.back() >= released_at;
  }));
  ASSERT_TRUE(eventually([&] { return station->status().pipeline_state == "running"; }));
  ASSERT_TRUE(eventually([&] { return pings.load() > pings_stalled; }));
  station->stop();
  const StationStatus after = station->status();

  // No output got a frame of the stale window: ticks after the stall began
  // and more than the maximum age before it ended.
  const std::int64_t stale_until = released_at - config.output_max_age_ns;
  for (const TimesSink* sink : {threaded_sink, inline_sink}) {
    const auto times = sink->times();
    EXPECT_TRUE(std::is_sorted(times.begin(), times.end())) << sink->name();
    const auto in_window = std::count_if(times.begin(), times.end(), [&](std::int64_t t) {
      return t > stalled_at && t < stale_until;
    });
    EXPECT_EQ(in_window, 0) << sink->name() << ": stale frames were sent";
    EXPECT_TRUE(std::any_of(times.begin(), times.end(), [&](std::int64_t t) {
      return t >= released_at;
    })) << sink->name();
  }
  // Every tick of that window was produced after the stall and skipped.
  const auto window_ticks = static_cast<std::uint64_t>((stale_until - stalled_at) / kPeriodNs) - 1;
  EXPECT_GE(after.stale_frames, window_ticks);
  // Each output counts what it did not send for age; the inline ones only
  // what the station skipped, the threaded one that and what aged in its queue.
  const OutputStatus* vmc_status = output(after, "vmc");
  const OutputStatus* inline_status = output(after, "inline");
  const OutputStatus* threaded_status = output(after, "threaded");
  ASSERT_TRUE(vmc_status && inline_status && threaded_status);
  EXPECT_EQ(vmc_status->stale, after.stale_frames);
  EXPECT_EQ(inline_status->stale, after.stale_frames);
  EXPECT_GE(threaded_status->stale, after.stale_frames);

  // The packets the full queue dropped reach devices[].drops, each under
  // the device whose packet it was.
  EXPECT_GT(after.packet_queue_dropped, 0U);
  const std::uint64_t per_device = std::accumulate(
      after.devices.begin(), after.devices.end(), std::uint64_t{0},
      [](std::uint64_t n, const DeviceStatus& d) { return n + d.drops_queue_full; });
  EXPECT_EQ(per_device, after.packet_queue_dropped);
  for (const auto& d : after.devices) EXPECT_EQ(d.drops, d.drops_queue_full + d.drops_transport);
}

// A virtual clock is never behind itself: nothing is ever stale, and the
// same seed gives the same frames as before.
TEST(StationStall, AVirtualClockNeverDropsForAge) {
  DaemonConfig config = test::simulated_config(100, 5);
  config.output_max_age_ns = 1;  // would drop everything in real time
  std::string error;
  auto station = Station::create(config, test::virtual_options(), error);
  ASSERT_TRUE(station) << error;
  auto sink = std::make_unique<TimesSink>("capture", false);
  TimesSink* capture = sink.get();
  station->add_sink(std::move(sink));
  ASSERT_TRUE(station->start(error)) << error;
  station->run_until(station->start_ns() + 2'000'000'000);
  station->flush_outputs();
  station->stop();
  const StationStatus s = station->status();
  EXPECT_EQ(s.stale_frames, 0U);
  EXPECT_EQ(capture->times().size(), s.frames);
  EXPECT_EQ(s.pipeline_state, "running");
}

}  // namespace
}  // namespace demtrack::daemon
