// Several demtrackd on one private DDS domain, each a simulated trainee
// with its own seed and station: an independent ROS 2-style subscriber
// (ros2_wire_subscriber.cpp, ROS 2's types from the test's own IDL)
// receives rt/tf and rt/<station>/joint_states of every station with
// nothing crossing stations; `demtrack stations` lists all three and
// loses the one that stops or is killed; by default nothing is bound to
// an address outside loopback (Cyclone 0.10's wildcard receive sockets
// excepted, daemon/outputs/dds/dds_domain.hpp).
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "subprocess_test_support.hpp"

#if !defined(DEMTRACKD_PATH) || !defined(DEMTRACK_CLI_PATH) || !defined(ROS2_WIRE_SUBSCRIBER_PATH)
#error "the programs' paths come from tests/daemon/CMakeLists.txt"
#endif

namespace demtrack::daemon {
namespace {

namespace fs = std::filesystem;

// 1 … 99: a domain of this process (dds_sink_test uses 100 … 199).
int test_domain() { return 1 + static_cast<int>(::getpid() % 99); }

class DdsStations : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("demtrack-dds-" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override {
    daemons_.clear();  // SIGKILL whatever still runs
    fs::remove_all(dir_);
  }
  std::string station(int i) const {
    return "bay" + std::to_string(::getpid()) + "_" + std::to_string(i);
  }

  // demtrackd i: seed i, station(i), the DDS output on the test's domain
  // with a 2 s lease and default (loopback) scope.
  void start_daemon(int i) {
    const fs::path config = dir_ / ("s" + std::to_string(i) + ".toml");
    std::ofstream(config) << "[source]\nkind = \"simulated\"\n[simulation]\nseed = " << i
                          << "\n[status]\nterminal = false\nsocket = \""
                          << (dir_ / ("s" + std::to_string(i) + ".sock")).string()
                          << "\"\n[[output.dds]]\nstation = \"" << station(i)
                          << "\"\ndomain = " << test_domain() << "\nlease_s = 2\n";
    daemons_.push_back(std::make_unique<test::Child>(
        std::vector<std::string>{DEMTRACKD_PATH, "-c", config.string(), "--no-status-view",
                                 "--duration", "60", "--log-level", "warn"}));
    ASSERT_TRUE(daemons_.back()->ok()) << daemons_.back()->error();
  }

  test::RunResult stations() {
    return test::run_program({DEMTRACK_CLI_PATH, "stations", "--domain",
                              std::to_string(test_domain()), "--listen", "1"});
  }

  // Lists until `n` of ours are there (discovery takes a moment after
  // start), at most a few tries.
  test::RunResult stations_until(std::size_t n) {
    test::RunResult r;
    for (int attempt = 0; attempt < 8; ++attempt) {
      r = stations();
      if (count_listed(r.out) == n) break;
    }
    return r;
  }

  std::size_t count_listed(const std::string& out) const {
    std::size_t n = 0;
    std::istringstream lines(out);
    for (std::string line; std::getline(lines, line);) {
      if (line.rfind("bay" + std::to_string(::getpid()) + "_", 0) == 0) ++n;
    }
    return n;
  }

  bool listed(const std::string& out, int i) const {
    return out.find("\n" + station(i) + "  user default  simulated  running") != std::string::npos;
  }

  fs::path dir_;
  std::vector<std::unique_ptr<test::Child>> daemons_;
};

// The median stamp error a subscriber may see: 50 ms, as a ROS 2 consumer
// needs; sanitizer builds of three daemons on a shared 2-core machine run
// several times slower, so there only the order of magnitude is checked.
#if defined(__SANITIZE_ADDRESS__)
constexpr const char* kMedianStampErrorMs = "250";
#else
constexpr const char* kMedianStampErrorMs = "50";
#endif

TEST_F(DdsStations, AnIndependentRos2SubscriberReceivesEveryStationsTopics) {
  for (int i = 1; i <= 3; ++i) start_daemon(i);
  const auto r = test::run_program({ROS2_WIRE_SUBSCRIBER_PATH, std::to_string(test_domain()), "50",
                                    kMedianStampErrorMs, station(1), station(2), station(3)});
  EXPECT_EQ(r.code, 0) << r.out << r.err;
  for (int i = 1; i <= 3; ++i) {
    EXPECT_NE(r.out.find(station(i) + ": tf "), std::string::npos) << r.out;
  }
  EXPECT_EQ(r.out.find("FAIL"), std::string::npos) << r.out;
}

TEST_F(DdsStations, AllThreeAreListedAndOneThatStopsIsNot) {
  for (int i = 1; i <= 3; ++i) start_daemon(i);
  test::RunResult r = stations_until(3);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(count_listed(r.out), 3u) << r.out;
  for (int i = 1; i <= 3; ++i) EXPECT_TRUE(listed(r.out, i)) << r.out;
  // The measured frame rate, near the configured 100 Hz once running (the
  // first announcement, at the first frame, says 0; one a second follows).
  const std::string rate_label = "running  frames ";
  double rate = 0;
  for (int attempt = 0; attempt < 5; ++attempt) {
    const std::size_t at = r.out.find(rate_label);
    ASSERT_NE(at, std::string::npos) << r.out;
    rate = std::stod(r.out.substr(at + rate_label.size()));  // "99.0 Hz (…)" → 99
    if (rate > 50.0) break;
    r = stations_until(3);
  }
  EXPECT_GT(rate, 50.0) << r.out;
  EXPECT_NE(r.out.find("dds 100.0 Hz  lease 2 s"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("    left_glove  "), std::string::npos) << r.out;  // with its state

  // A clean stop (SIGTERM): its writer leaves the domain.
  ::kill(daemons_[1]->pid(), SIGTERM);
  EXPECT_EQ(daemons_[1]->wait(), 0) << daemons_[1]->err();
  r = stations_until(2);
  EXPECT_EQ(count_listed(r.out), 2u) << r.out;
  EXPECT_TRUE(listed(r.out, 1)) << r.out;
  EXPECT_FALSE(listed(r.out, 2)) << r.out;
  EXPECT_TRUE(listed(r.out, 3)) << r.out;

  // Killed: nothing says goodbye; gone within its lease.
  ::kill(daemons_[2]->pid(), SIGKILL);
  daemons_[2]->wait();
  r = stations_until(1);
  EXPECT_EQ(count_listed(r.out), 1u) << r.out;
  EXPECT_TRUE(listed(r.out, 1)) << r.out;
}

TEST_F(DdsStations, NothingIsBoundOutsideLoopbackByDefault) {
  start_daemon(1);
  ASSERT_EQ(count_listed(stations_until(1).out), 1u);  // the DDS output runs
  const pid_t pid = daemons_[0]->pid();
  const auto ss = test::run_program({"/usr/bin/ss", "-H", "-tuanp"});
  if (ss.code != 0) GTEST_SKIP() << "ss (iproute2) is not available: " << ss.err;
  std::istringstream lines(ss.out);
  int sockets = 0;
  for (std::string line; std::getline(lines, line);) {
    if (line.find("pid=" + std::to_string(pid) + ",") == std::string::npos) continue;
    ++sockets;
    std::istringstream fields(line);
    std::string proto, state, recv_q, send_q, local;
    fields >> proto >> state >> recv_q >> send_q >> local;
    const std::string address = local.substr(0, local.rfind(':'));
    // Loopback, or the wildcard Cyclone 0.10 binds receive sockets to
    // whatever the interface setting (the unit's IPAddressDeny= covers it).
    const bool allowed = address.rfind("127.", 0) == 0 || address == "[::1]" ||
                         address == "0.0.0.0" || address == "*" || address == "[::]";
    EXPECT_TRUE(allowed) << line;
  }
  EXPECT_GT(sockets, 0) << ss.out;
}

}  // namespace
}  // namespace demtrack::daemon
