// Soak: the simulated standard station for minutes of simulated time on the
// virtual clock (as fast as the CPU allows), resident memory, open file
// descriptors and threads sampled every simulated minute after a minute's
// warm-up: memory must stay within a bound, fds and threads constant. The
// short form runs in CI; DEMTRACK_SOAK_MINUTES sets the length, and
// bench/daemon/run-soak runs the long form and prints the figures.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <memory>
#include <string>

#include "daemon/station/station.hpp"
#include "station_test_support.hpp"

namespace demtrack::daemon {
namespace {

constexpr std::int64_t kMinuteNs = 60'000'000'000;
// Growth allowed after the warm-up: allocator slack and the trainee's
// motion sessions, far below a leak of one allocation per frame
// (6,000 frames a simulated minute).
constexpr std::int64_t kMaxGrowthKiB = std::int64_t{16} * 1024;

std::int64_t rss_kib() {
  std::ifstream statm("/proc/self/statm");
  std::int64_t size = 0, resident = 0;
  statm >> size >> resident;
  return resident * (sysconf(_SC_PAGESIZE) / 1024);
}

int open_fds() {
  std::error_code ec;
  const auto it = std::filesystem::directory_iterator("/proc/self/fd", ec);
  return ec ? -1 : static_cast<int>(std::distance(begin(it), end(it)));
}

int threads() {
  std::ifstream status("/proc/self/status");
  std::string key;
  while (status >> key) {
    if (key == "Threads:") {
      int n = 0;
      status >> n;
      return n;
    }
  }
  return -1;
}

// Counts frames; a sink with a thread of its own, like the disk and DDS outputs.
class CountingSink final : public FrameSink {
 public:
  std::string name() const override { return "count"; }
  void write(const fusion::Frame& /*frame*/) override { frames_.fetch_add(1); }
  SinkStats stats() const override {
    SinkStats s;
    s.frames = frames_.load();
    return s;
  }

 private:
  std::atomic<std::uint64_t> frames_{0};
};

TEST(Soak, MinutesOfSimulatedTimeInBoundedMemory) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "ASan keeps freed memory in quarantine: RSS grows by design";
#endif
  int minutes = 3;
  // Read before the station starts any thread.
  // NOLINTNEXTLINE(concurrency-mt-unsafe)
  if (const char* m = std::getenv("DEMTRACK_SOAK_MINUTES"))
    minutes = std::max(1, static_cast<int>(std::strtol(m, nullptr, 10)));
  std::string error;
  auto station = Station::create(test::simulated_config(100, 7), test::virtual_options(), error);
  ASSERT_TRUE(station) << error;
  auto sink = std::make_unique<CountingSink>();
  const CountingSink* counted = sink.get();
  station->add_sink(std::move(sink));
  ASSERT_TRUE(station->start(error)) << error;

  std::int64_t t = station->start_ns() + kMinuteNs;  // warm-up
  station->run_until(t);
  station->flush_outputs();
  const std::int64_t rss0 = rss_kib();
  const int fds0 = open_fds();
  const int threads0 = threads();
  std::int64_t rss_max = rss0;
  for (int i = 0; i < minutes; ++i) {
    t += kMinuteNs;
    station->run_until(t);
    station->flush_outputs();
    rss_max = std::max(rss_max, rss_kib());
    EXPECT_EQ(open_fds(), fds0) << "after simulated minute " << i + 1;
    EXPECT_EQ(threads(), threads0) << "after simulated minute " << i + 1;
  }
  station->stop();  // flushes the output and takes the last snapshot
  const StationStatus s = station->status();
  const std::int64_t rss_end = rss_kib();
  std::cout << "soak: " << minutes << " simulated min after 1 min warm-up, " << s.frames
            << " frames; RSS " << rss0 << " KiB -> " << rss_end << " KiB (max " << rss_max
            << " KiB); fds " << fds0 << "; threads " << threads0 << "\n";
  EXPECT_LE(rss_max - rss0, kMaxGrowthKiB);
  // Every tick of the simulated time became a frame and reached the output
  // (but the last output delay's, fusion.output_delay_ms = 12: two ticks).
  EXPECT_GE(s.frames, static_cast<std::uint64_t>(minutes + 1) * 60 * 100 - 2);
  EXPECT_EQ(counted->stats().frames, s.frames);
  ASSERT_EQ(s.outputs.size(), 1U);
  EXPECT_EQ(s.outputs[0].dropped, 0U);
}

}  // namespace
}  // namespace demtrack::daemon
