// `demtrack replay`: a recording made by `demtrack sim` played as fast as
// possible into a VMC receiver in the test; arguments and damage reported.
#include "daemon/cli/replay_command.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "daemon/cli/sim_command.hpp"
#include "tests/daemon/output_test_support.hpp"
#include "tests/daemon/replay_commands_fixture.hpp"

namespace demtrack::daemon {
namespace {

struct ReplayCommand : test::RecordingFiles {
  std::string simulate(const std::string& name) {
    SimCommandOptions o;
    o.output = path(name);
    o.duration_s = 1;
    o.calibration = false;
    std::ostringstream out, err;
    EXPECT_EQ(run_sim_command(o, out, err), 0) << err.str();
    return o.output;
  }
};

TEST_F(ReplayCommand, PlaysIntoVmcAsFastAsPossible) {
  const std::string file = simulate("s.mcap");
  test::UdpReceiver rx;
  ReplayCommandOptions o;
  o.file = file;
  o.speed = 0;
  o.vmc_port = rx.port();
  std::ostringstream out, err;
  ASSERT_EQ(run_replay_command(o, out, err), 0) << err.str();
  EXPECT_NE(out.str().find(" frames; vmc"), std::string::npos) << out.str();
  // VMC bundles arrived and parse as OSC, carrying Unity bone names.
  int datagrams = 0, bones = 0;
  while (auto d = rx.receive(500)) {
    ++datagrams;
    EXPECT_LT(d->size(), 1400U);
    const std::string text(d->begin(), d->end());
    if (text.find("/VMC/Ext/Bone/Pos") != std::string::npos) ++bones;
  }
  EXPECT_GT(datagrams, 30);
  EXPECT_GT(bones, 10);
}

TEST_F(ReplayCommand, SeekSkipsTheStartAndDamageIsExitTwo) {
  const std::string file = simulate("s.mcap");
  ReplayCommandOptions o;
  o.file = file;
  o.speed = 0;
  o.vmc = false;
  std::ostringstream full, e1;
  ASSERT_EQ(run_replay_command(o, full, e1), 0) << e1.str();
  o.seek_s = 0.5;
  std::ostringstream half, e2;
  ASSERT_EQ(run_replay_command(o, half, e2), 0) << e2.str();
  const auto frames = [](const std::string& s) {
    const auto at = s.find(" frames");
    const auto from = s.rfind(' ', at - 1) + 1;
    return std::stoi(s.substr(from, at - from));
  };
  EXPECT_GT(frames(full.str()), 90);
  EXPECT_LT(frames(half.str()), frames(full.str()) * 2 / 3) << half.str();

  // A cut file plays up to the damage and says so.
  const std::string cut = path("cut.mcap");
  {
    std::ifstream in(file, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), {});
    std::ofstream(cut, std::ios::binary) << bytes.substr(0, bytes.size() * 6 / 10);
  }
  o.file = cut;
  o.seek_s = 0;
  std::ostringstream o3, e3;
  EXPECT_EQ(run_replay_command(o, o3, e3), 2) << e3.str();
  EXPECT_NE(e3.str().find("damaged"), std::string::npos) << e3.str();
}

TEST_F(ReplayCommand, RejectsBadArgumentsAndMissingFiles) {
  ReplayCommandOptions o;
  o.file = path("none.mcap");
  std::ostringstream out, err;
  EXPECT_EQ(run_replay_command(o, out, err), 1);
  EXPECT_NE(err.str().find("none.mcap"), std::string::npos) << err.str();
  o.speed = -1;
  std::ostringstream e2;
  EXPECT_EQ(run_replay_command(o, out, e2), 1);
  EXPECT_NE(e2.str().find("--speed must be"), std::string::npos) << e2.str();
}

}  // namespace
}  // namespace demtrack::daemon
