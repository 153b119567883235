// `demtrack calibrate` beside a running demtrackd (the real programs): the
// plan runs on the daemon's station over its control socket while the
// daemon keeps streaming, the command shows the plan's steps and their
// end and writes the result; a second calibration while one runs is
// refused with the reason; with no daemon the command runs standalone.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include "subprocess_test_support.hpp"

#ifndef DEMTRACKD_PATH
#error "DEMTRACKD_PATH (the demtrackd binary) comes from tests/daemon/CMakeLists.txt"
#endif

namespace demtrack::daemon {
namespace {

namespace fs = std::filesystem;

constexpr std::int64_t kGuardNs = 30'000'000'000;  // a failure guard only

// Counts the datagrams arriving at a loopback UDP port, on its own thread.
class DatagramCounter {
 public:
  DatagramCounter() {
    fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    (void)::bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a);
    socklen_t len = sizeof a;
    ::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len);
    port_ = ntohs(a.sin_port);
    thread_ = std::thread([this] {
      char buf[65536];
      while (!stop_) {
        pollfd p{fd_, POLLIN, 0};
        if (::poll(&p, 1, 50) > 0 && ::recv(fd_, buf, sizeof buf, 0) > 0) ++count_;
      }
    });
  }
  ~DatagramCounter() {
    stop_ = true;
    thread_.join();
    ::close(fd_);
  }
  DatagramCounter(const DatagramCounter&) = delete;
  DatagramCounter& operator=(const DatagramCounter&) = delete;
  std::uint16_t port() const { return port_; }
  std::uint64_t count() const { return count_.load(); }

 private:
  int fd_ = -1;
  std::uint16_t port_ = 0;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> count_{0};
  std::thread thread_;
};

class CalibrateBesideDaemon : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("demtrack-calbeside-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string socket() const { return (dir_ / "s.sock").string(); }
  std::string calibration() const { return (dir_ / "cal.toml").string(); }
  // The simulated standard station streaming the DEM stream to `port`,
  // its status socket in dir_, no page; `auto_calibrate`: the trainee's
  // full plan at start.
  std::string config(std::uint16_t port, bool auto_calibrate) const {
    std::string file = (dir_ / "station.toml").string();
    std::ofstream(file) << "[source]\nkind = \"simulated\"\n\n[simulation]\nauto_calibrate = "
                        << (auto_calibrate ? "true" : "false") << "\n\n[user]\ncalibration = \""
                        << calibration() << "\"\n\n[status]\nsocket = \"" << socket()
                        << "\"\nterminal = false\n\n[view]\nenabled = false\n\n"
                           "[[output.dem_stream]]\nport = "
                        << port << "\n";
    return file;
  }
  static bool wait_for_log(test::Child& c, const std::string& text) {
    const std::int64_t guard = test::monotonic_now_ns() + kGuardNs;
    while (c.err().find(text) == std::string::npos && test::monotonic_now_ns() < guard &&
           c.pump(50)) {
    }
    return c.err().find(text) != std::string::npos;
  }
  fs::path dir_;
};

TEST_F(CalibrateBesideDaemon, RunsThePlanOnTheDaemonWhichKeepsStreaming) {
  DatagramCounter stream;
  const std::string cfg = config(stream.port(), false);
  test::Child daemon({DEMTRACKD_PATH, "-c", cfg, "--no-status-view", "--duration", "40"});
  ASSERT_TRUE(daemon.ok()) << daemon.error();
  ASSERT_TRUE(wait_for_log(daemon, "status at ")) << daemon.err();

  const std::uint64_t before = stream.count();
  const test::RunResult r = test::run_program(
      {DEMTRACK_CLI_PATH, "calibrate", "-c", cfg, "--plan", "standard", "--log-level", "error"});
  const std::uint64_t during = stream.count() - before;
  daemon.pump(0);
  // The plan's five steps, each headed and ended, on the daemon.
  EXPECT_NE(r.out.find("on the running demtrackd"), std::string::npos) << r.out << r.err;
  for (int step = 1; step <= 5; ++step) {
    EXPECT_NE(r.out.find("Step " + std::to_string(step) + "/5"), std::string::npos) << r.out;
  }
  EXPECT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("wrote " + calibration()), std::string::npos) << r.out;
  EXPECT_TRUE(fs::exists(calibration()));
  EXPECT_NE(daemon.err().find("calibration started (standard plan"), std::string::npos)
      << daemon.err();
  // 8.8 s of plan at 100 frames/s: the outputs never stopped.
  EXPECT_GT(during, 500u);
  ::kill(daemon.pid(), SIGTERM);
  EXPECT_EQ(daemon.wait(), 0) << daemon.err();
}

TEST_F(CalibrateBesideDaemon, IsRefusedWithTheReasonWhileACalibrationRuns) {
  DatagramCounter stream;
  const std::string cfg = config(stream.port(), true);  // the full plan, 25.8 s, from the start
  test::Child daemon({DEMTRACKD_PATH, "-c", cfg, "--no-status-view", "--duration", "20"});
  ASSERT_TRUE(daemon.ok()) << daemon.error();
  ASSERT_TRUE(wait_for_log(daemon, "status at ")) << daemon.err();
  const test::RunResult r =
      test::run_program({DEMTRACK_CLI_PATH, "calibrate", "-c", cfg, "--log-level", "error"});
  EXPECT_EQ(r.code, 2) << r.out << r.err;
  EXPECT_NE(r.err.find("the running demtrackd refused: calibration refused: a calibration is "
                       "running (step "),
            std::string::npos)
      << r.err;
  EXPECT_FALSE(fs::exists(calibration()));
  ::kill(daemon.pid(), SIGTERM);
  EXPECT_EQ(daemon.wait(), 0) << daemon.err();
}

TEST_F(CalibrateBesideDaemon, RunsStandaloneWhenNoDaemonIsThere) {
  const std::string cfg = config(9, false);  // discard port: nothing listens
  const test::RunResult r = test::run_program(
      {DEMTRACK_CLI_PATH, "calibrate", "-c", cfg, "--plan", "standard", "--log-level", "error"});
  EXPECT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_EQ(r.out.find("on the running demtrackd"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("(the simulated trainee performs them)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("Step 5/5"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("wrote " + calibration()), std::string::npos) << r.out;
}

}  // namespace
}  // namespace demtrack::daemon
