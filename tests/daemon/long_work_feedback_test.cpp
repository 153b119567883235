// Feedback on long work (daemon/cli/progress_bar.hpp): the bar draws only
// when enabled, at most 4 times a second, and ends on the true end; the
// real `demtrack sim` and `demtrack replay` answer Ctrl-C (SIGINT) with a
// summary and exit code 130, and sim leaves a finished, valid file.
#include "daemon/cli/progress_bar.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <csignal>
#include <filesystem>
#include <functional>
#include <sstream>
#include <string>

#include "daemon/cli/replay_command.hpp"
#include "daemon/cli/sim_command.hpp"
#include "sim/mcap/mcap_reader.hpp"
#include "sim/mcap/mcap_recover.hpp"
#include "subprocess_test_support.hpp"
#include "tests/daemon/output_test_support.hpp"
#include "tests/daemon/replay_commands_fixture.hpp"

#ifndef DEMTRACK_CLI_PATH
#error "DEMTRACK_CLI_PATH (the demtrack binary) comes from tests/daemon/CMakeLists.txt"
#endif

namespace demtrack::daemon {
namespace {

struct LongWorkFeedback : test::RecordingFiles {};

TEST_F(LongWorkFeedback, DisabledBarWritesNothing) {
  std::ostringstream err;
  {
    ProgressBar bar(err, "x", false);
    bar.update(0.5, "half");
    bar.finish(1.0, "done");
  }
  EXPECT_EQ(err.str(), "");
}

TEST_F(LongWorkFeedback, BarRedrawsAtMostFourTimesASecondAndEndsOnTheFinish) {
  std::ostringstream err;
  ProgressBar bar(err, "job", true);
  bar.update(0.25, "first");
  bar.update(0.5, "too soon to draw");
  bar.finish(1.0, "all 7 written");
  const std::string s = err.str();
  EXPECT_NE(s.find("job [#######.......................] 25%  first"), std::string::npos) << s;
  EXPECT_EQ(s.find("too soon"), std::string::npos) << s;
  EXPECT_NE(s.find("job [##############################] 100%  all 7 written"), std::string::npos)
      << s;
  EXPECT_EQ(s.back(), '\n');
  bar.update(0.3, "after the end");
  EXPECT_EQ(err.str(), s);
}

TEST_F(LongWorkFeedback, ReplayBarReachesTheTrueEnd) {
  SimCommandOptions so;
  so.output = path("s.mcap");
  so.duration_s = 1;
  so.calibration = false;
  std::ostringstream sout, serr;
  ASSERT_EQ(run_sim_command(so, sout, serr), 0) << serr.str();
  ReplayCommandOptions o;
  o.file = so.output;
  o.speed = 0;
  o.vmc = false;
  o.progress = true;
  std::ostringstream out, err;
  ASSERT_EQ(run_replay_command(o, out, err), 0) << err.str();
  // The last drawing is the full bar with every frame counted.
  const std::string e = err.str();
  const auto last = e.rfind("replay [");
  ASSERT_NE(last, std::string::npos) << e;
  EXPECT_EQ(e.compare(last, 49, "replay [##############################] 100%  1.0"), 0)
      << e.substr(last);
  const auto frames_at = out.str().find(" frames");
  ASSERT_NE(frames_at, std::string::npos) << out.str();
  const auto comma = out.str().rfind(", ", frames_at);
  const std::string n = out.str().substr(comma + 2, frames_at - comma - 2);
  EXPECT_NE(e.find(", " + n + " frames", last), std::string::npos) << e.substr(last);
}

// Starts `argv`, waits until `working()` says it is in its main loop
// (its Ctrl-C handler installed; a failure guard of 60 s only), sends
// SIGINT, waits for it.
test::RunResult interrupt_when(const std::vector<std::string>& argv,
                               const std::function<bool()>& working) {
  test::RunResult r;
  test::Child c(argv);
  if (!c.ok()) return r;
  const std::int64_t guard = test::monotonic_now_ns() + 60'000'000'000;
  while (!working() && test::monotonic_now_ns() < guard && c.pump(20)) {
  }
  ::kill(c.pid(), SIGINT);
  r.code = c.wait();
  r.out = c.out();
  r.err = c.err();
  return r;
}

TEST_F(LongWorkFeedback, SimInterruptedEndsWithASummaryAndAFinishedFile) {
  const std::string file = path("long.mcap");
  // Ten minutes would take far longer than the test waits.
  // The session's chunks are written in the main loop (the header alone
  // is far smaller).
  const auto r = interrupt_when(
      {DEMTRACK_CLI_PATH, "sim", "-o", file, "--duration", "600", "--no-calibration"}, [&] {
        std::error_code ec;
        return std::filesystem::file_size(file, ec) > 2'000'000 && !ec;
      });
  EXPECT_EQ(r.code, kExitInterrupted) << r.out << r.err;
  EXPECT_NE(r.out.find(" s of 600 s simulated"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(" messages, "), std::string::npos) << r.out;
  EXPECT_NE(r.err.find("demtrack sim: interrupted"), std::string::npos) << r.err;
  EXPECT_TRUE(mcap::inspect_file_ends(file).finished);
  const mcap::Reader rd = mcap::Reader::open_file(file);
  EXPECT_TRUE(rd.ok()) << rd.first_error();
  EXPECT_GT(rd.read_all().size(), 0U);
}

TEST_F(LongWorkFeedback, ReplayInterruptedEndsWithASummary) {
  SimCommandOptions so;
  so.output = path("s.mcap");
  so.duration_s = 5;
  so.calibration = false;
  std::ostringstream sout, serr;
  ASSERT_EQ(run_sim_command(so, sout, serr), 0) << serr.str();
  // VMC datagrams arrive once it plays.
  test::UdpReceiver rx;
  const auto r = interrupt_when({DEMTRACK_CLI_PATH, "replay", so.output, "--speed", "1",
                                 "--vmc-port", std::to_string(rx.port())},
                                [&] { return rx.receive(20).has_value(); });
  EXPECT_EQ(r.code, kExitInterrupted) << r.out << r.err;
  EXPECT_NE(r.out.find("demtrack replay: " + so.output + ": "), std::string::npos) << r.out;
  EXPECT_NE(r.err.find("demtrack replay: interrupted at "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(" of 5.0 s"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace demtrack::daemon
