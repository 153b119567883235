// The rate-limited drop line (daemon/status/drop_report.hpp): nothing while
// nothing is lost, every reason with what changed since the last line, at
// most one line per period with nothing missed in between, and each output
// (a future view client as well) under its own name. Then a station on the
// virtual clock that loses packets and frames for 20 s logs it every 5 s,
// not every snapshot.
#include <gtest/gtest.h>
#include <spdlog/sinks/ringbuffer_sink.h>
#include <spdlog/spdlog.h>

#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "daemon/status/drop_report.hpp"
#include "daemon/status/status_json.hpp"
#include "station_test_support.hpp"

namespace demtrack::daemon {
namespace {

constexpr std::int64_t kSecond = 1'000'000'000;
constexpr std::int64_t kMaxAge = 100'000'000;

StationStatus quiet_status() {
  StationStatus s;
  s.packet_queue_capacity = 128;
  DeviceStatus left;
  left.slot = "left-glove";
  DeviceStatus imu;
  imu.slot = "forearm";
  s.devices = {left, imu};
  OutputStatus vmc;
  vmc.name = "vmc:127.0.0.1:39539";
  OutputStatus view;
  view.name = "view:client-1";
  s.outputs = {vmc, view};
  return s;
}

bool has(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

TEST(DropReport, NothingLostNoLine) {
  DropReport r(5 * kSecond);
  const StationStatus s = quiet_status();
  EXPECT_FALSE(r.line(kSecond, s, kMaxAge));
  EXPECT_FALSE(r.line(100 * kSecond, s, kMaxAge));
}

TEST(DropReport, EveryReasonWithItsCountSinceTheLastLine) {
  DropReport r(5 * kSecond);
  StationStatus s = quiet_status();
  s.packet_queue_dropped = 12;
  s.devices[0].drops_queue_full = 10;
  s.devices[0].drops_transport = 3;
  s.devices[0].drops = 13;
  s.devices[1].drops_queue_full = 2;
  s.devices[1].drops = 2;
  s.late_packets = 4;
  s.stale_frames = 40;
  s.outputs[0].stale = 40;
  s.outputs[1].dropped = 7;
  s.outputs[1].stale = 40;
  const auto line = r.line(kSecond, s, kMaxAge);
  ASSERT_TRUE(line);
  EXPECT_TRUE(has(*line, "12 packets (packet queue full, of 128)")) << *line;
  EXPECT_TRUE(has(*line, "3 packets (device read queues full)")) << *line;
  EXPECT_TRUE(has(*line, "4 late packets")) << *line;
  EXPECT_TRUE(has(*line, "40 stale frames (older than 100 ms, not sent)")) << *line;
  EXPECT_TRUE(has(*line, "vmc:127.0.0.1:39539 0 (queue full) 40 (stale)")) << *line;
  EXPECT_TRUE(has(*line, "view:client-1 7 (queue full) 40 (stale)")) << *line;
  EXPECT_TRUE(has(*line, "totals per device: left-glove 13, forearm 2")) << *line;
}

TEST(DropReport, WithoutAMaximumAgeTheStaleReasonSaysSo) {
  DropReport r(kSecond);
  StationStatus s = quiet_status();
  s.late_packets = 1;
  const auto line = r.line(kSecond, s, 0);
  ASSERT_TRUE(line);
  EXPECT_TRUE(has(*line, "0 stale frames (no maximum age)")) << *line;
}

TEST(DropReport, AtMostOneLinePerPeriodAndNothingMissedBetween) {
  DropReport r(5 * kSecond);
  StationStatus s = quiet_status();
  s.packet_queue_dropped = 1;
  ASSERT_TRUE(r.line(10 * kSecond, s, kMaxAge));
  // More losses within the period: held back, not forgotten.
  s.packet_queue_dropped = 5;
  s.outputs[0].dropped = 2;
  EXPECT_FALSE(r.line(11 * kSecond, s, kMaxAge));
  s.packet_queue_dropped = 9;
  EXPECT_FALSE(r.line(14 * kSecond, s, kMaxAge));
  const auto next = r.line(15 * kSecond, s, kMaxAge);
  ASSERT_TRUE(next);
  EXPECT_TRUE(has(*next, "8 packets (packet queue full")) << *next;
  EXPECT_TRUE(has(*next, "vmc:127.0.0.1:39539 2 (queue full) 0 (stale)")) << *next;
  // An output that lost nothing since is not listed.
  EXPECT_FALSE(has(*next, "view:client-1")) << *next;
  // Nothing new: no line, however long after.
  EXPECT_FALSE(r.line(60 * kSecond, s, kMaxAge));
}

TEST(DropReport, AnOutputReplacedByAReloadCountsFromZero) {
  DropReport r(kSecond);
  StationStatus s = quiet_status();
  s.outputs[0].dropped = 50;
  ASSERT_TRUE(r.line(kSecond, s, kMaxAge));
  s.outputs[0].dropped = 3;  // a new runner under the same name
  const auto line = r.line(3 * kSecond, s, kMaxAge);
  ASSERT_TRUE(line);
  EXPECT_TRUE(has(*line, "vmc:127.0.0.1:39539 3 (queue full)")) << *line;
}

// A sink that takes one frame and then holds its thread until released,
// so its queue fills and the rest are dropped there.
class StuckSink final : public FrameSink {
 public:
  std::string name() const override { return "stuck-view"; }
  void write(const fusion::Frame& /*f*/) override {
    std::unique_lock lock(mutex_);
    ++written_;
    released_cv_.wait(lock, [&] { return released_; });
  }
  SinkStats stats() const override {
    std::lock_guard lock(mutex_);
    SinkStats s;
    s.frames = written_;
    return s;
  }
  void release() {
    {
      std::lock_guard lock(mutex_);
      released_ = true;
    }
    released_cv_.notify_all();
  }

 private:
  mutable std::mutex mutex_;
  std::condition_variable released_cv_;
  bool released_ = false;
  std::uint64_t written_ = 0;
};

// The default logger's lines containing `needle`, while alive.
class LogLines {
 public:
  LogLines() : sink_(std::make_shared<spdlog::sinks::ringbuffer_sink_mt>(4096)) {
    spdlog::default_logger()->sinks().push_back(sink_);
  }
  ~LogLines() {
    auto& sinks = spdlog::default_logger()->sinks();
    std::erase(sinks, std::static_pointer_cast<spdlog::sinks::sink>(sink_));
  }
  LogLines(const LogLines&) = delete;
  LogLines& operator=(const LogLines&) = delete;
  std::vector<std::string> containing(const std::string& needle) const {
    std::vector<std::string> out;
    for (const auto& m : sink_->last_raw()) {
      std::string text(m.payload.data(), m.payload.size());
      if (m.level == spdlog::level::warn && has(text, needle)) out.push_back(std::move(text));
    }
    return out;
  }

 private:
  std::shared_ptr<spdlog::sinks::ringbuffer_sink_mt> sink_;
};

TEST(StationDropLog, LossesForTwentySecondsAreLoggedEveryFiveWithTheirReasons) {
  DaemonConfig config = test::simulated_config(100, 3);
  StationOptions options = test::virtual_options();
  options.sim_step_ns = 50'000'000;  // a step's packets overflow the tiny queue
  options.packet_queue_capacity = 4;
  options.sink_queue_capacity = 4;
  std::string error;
  auto station = Station::create(config, std::move(options), error);
  ASSERT_TRUE(station) << error;
  auto stuck = std::make_unique<StuckSink>();
  StuckSink* stuck_sink = stuck.get();
  station->add_sink(std::move(stuck));
  ASSERT_TRUE(station->start(error)) << error;
  const LogLines log;
  station->run_until(station->start_ns() + 20 * kSecond);
  const StationStatus s = station->status();
  stuck_sink->release();
  station->stop();

  const auto lines = log.containing("dropped since the last report");
  // Losses in every snapshot (ten a second): one line at the first, then
  // one per 5 s of the station's clock.
  ASSERT_GE(lines.size(), 4U);
  EXPECT_LE(lines.size(), 5U);
  EXPECT_GT(s.packet_queue_dropped, 0U);
  EXPECT_FALSE(has(lines.front(), " 0 packets (packet queue full")) << lines.front();
  EXPECT_TRUE(has(lines.front(), "packets (packet queue full, of 4)")) << lines.front();
  // The stuck output is named with its queue's drops.
  EXPECT_TRUE(has(lines.back(), "stuck-view ")) << lines.back();
  EXPECT_FALSE(has(lines.back(), "stuck-view 0 (queue full)")) << lines.back();

  // And the status has the same counts per output, in its JSON too.
  const OutputStatus* view = nullptr;
  for (const auto& o : s.outputs)
    if (o.name == "stuck-view") view = &o;
  ASSERT_NE(view, nullptr);
  EXPECT_GT(view->dropped, 0U);
  std::string why;
  const auto parsed = parse_status_json(to_json(s), why);
  ASSERT_TRUE(parsed) << why;
  ASSERT_EQ(parsed->outputs.size(), s.outputs.size());
  bool found = false;
  for (const auto& o : parsed->outputs) {
    if (o.name != "stuck-view") continue;
    found = true;
    EXPECT_EQ(o.dropped, view->dropped);
    EXPECT_EQ(o.stale, view->stale);
  }
  EXPECT_TRUE(found);
}

}  // namespace
}  // namespace demtrack::daemon
