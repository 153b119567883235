// A recording survives kill -9: the real `demtrack record` records the
// simulated station in real time, is killed with SIGKILL after ~1.5 s, and
// the file is rebuilt with sim/mcap/mcap_recover.hpp (what `demtrack recover`
// runs). The recovered file must be valid (no CRC or other errors), keep
// the data up to shortly before the kill, and hold at least every message
// the child reported as recorded a little earlier.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

#include "sim/mcap/mcap_reader.hpp"
#include "sim/mcap/mcap_recover.hpp"
#include "sim/recording/recording.hpp"
#include "subprocess_test_support.hpp"

#ifndef DEMTRACK_CLI_PATH
#error "DEMTRACK_CLI_PATH (the demtrack binary) comes from tests/daemon/CMakeLists.txt"
#endif

namespace demtrack::daemon {
namespace {

namespace fs = std::filesystem;

// What a SIGKILL may lose, by design (daemon/station/recording_sink.hpp): the open
// chunk, closed at the latest 50 ms after its first message, plus up to
// one 50 ms poll of the writer thread: 100 ms.
constexpr std::int64_t kDesignLossNs = 100'000'000;
// Scheduling: the child's source, pipeline and writer threads share 2
// cores with other builds and tests; each may wait a few 10 ms time
// slices before it runs. 150 ms of margin measured enough on a machine
// with load ≈ 12 (see the printed slack).
constexpr std::int64_t kSchedulingMarginNs = 150'000'000;

TEST(SigkillRecording, RecoveredFileKeepsDataUpToTheKill) {
  const fs::path dir =
      fs::temp_directory_path() / ("demtrack-sigkill-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string config = (dir / "station.toml").string();
  std::ofstream(config) << "[source]\nkind = \"simulated\"\n\n[simulation]\nseed = 4\n\n"
                           "[fusion]\noutput_rate_hz = 100\n";
  const std::string file = (dir / "killed.mcap").string();

  test::Child child({DEMTRACK_CLI_PATH, "record", "-c", config, "-o", file, "--progress"});
  ASSERT_TRUE(child.ok()) << child.error();
  ASSERT_TRUE(child.wait_for_stdout("demtrack record: recording " + file + " from t=", 20'000))
      << child.out() << child.err();
  const std::int64_t started = test::monotonic_now_ns();
  while (test::monotonic_now_ns() - started < 1'500'000'000) child.pump(20);
  const std::int64_t kill_ns = test::monotonic_now_ns();
  ASSERT_EQ(::kill(child.pid(), SIGKILL), 0);
  EXPECT_EQ(child.wait(), 128 + SIGKILL);

  // The child's own progress lines: "…: S s, N messages, B bytes at t=T ns".
  // (sscanf, not <regex>: GCC 12's -O1 ASan build warns inside std::regex.)
  std::uint64_t reported = 0;
  std::int64_t reported_at = 0;
  const std::string out = child.out();
  std::istringstream lines(out);
  for (std::string l; std::getline(lines, l);) {
    const auto comma = l.find(" s, ");
    if (comma == std::string::npos) continue;
    unsigned long long messages = 0, bytes = 0;
    long long at = 0;
    // A line that does not match fails the count of 3 and is skipped; the
    // numbers are the program's own, far from overflow.
    // NOLINTNEXTLINE(cert-err34-c)
    if (std::sscanf(l.c_str() + comma + 4, "%llu messages, %llu bytes at t=%lld ns", &messages,
                    &bytes, &at) != 3)
      continue;
    if (at <= kill_ns - kDesignLossNs - kSchedulingMarginNs) {
      reported = messages;
      reported_at = at;
    }
  }
  EXPECT_GT(reported, 0U) << "no progress line early enough in:\n" << out;

  const std::string recovered = (dir / "recovered.mcap").string();
  const mcap::RecoverReport report = mcap::recover_file(file, recovered);
  ASSERT_TRUE(report.ok) << report.error;
  for (const auto& e : report.input_errors) {
    // A cut file: the end is missing, nothing inside is corrupt.
    EXPECT_NE(e.kind, mcap::ReadErrorKind::bad_crc) << e.message;
    EXPECT_NE(e.kind, mcap::ReadErrorKind::bad_chunk) << e.message;
  }
  const mcap::Reader reader = mcap::Reader::open_file(recovered);
  EXPECT_TRUE(reader.ok()) << reader.first_error();
  EXPECT_TRUE(reader.has_summary());
  EXPECT_EQ(reader.error_count(mcap::ReadErrorKind::bad_crc), 0U);
  EXPECT_GE(report.messages, reported) << "messages reported at t=" << reported_at;

  std::int64_t last = 0;
  std::uint64_t frames = 0;
  // Log times are wall-clock; the kill time is CLOCK_MONOTONIC.
  std::string clock_error;
  const auto clock = mcap::read_clock(reader, clock_error);
  ASSERT_TRUE(clock) << clock_error;
  reader.for_each_message(mcap::Order::file, [&](const mcap::MessageRef& m) {
    last = std::max(last, static_cast<std::int64_t>(m.log_time) - clock->offset_ns());
    if (m.channel->topic == "/frames") ++frames;
    return true;
  });
  const std::int64_t slack = kill_ns - last;
  std::printf("killed at %lld ns, last message at %lld ns: %.1f ms before; %llu messages kept\n",
              static_cast<long long>(kill_ns), static_cast<long long>(last),
              static_cast<double>(slack) * 1e-6, static_cast<unsigned long long>(report.messages));
  EXPECT_GT(frames, 50U);
  EXPECT_LT(last, kill_ns) << "the file cannot hold data from after the kill";
  EXPECT_LE(slack, kDesignLossNs + kSchedulingMarginNs);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace demtrack::daemon
