// The real programs writing into pipes whose reader has left: `demtrackd
// 2>&1 | head -2` during start-up, `demtrack check-config F | head -0`,
// and a recording to a FIFO whose reader quits. Each write then fails
// with EPIPE; the program must go on (exit 0), not die of SIGPIPE (141).
#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "subprocess_test_support.hpp"

#ifndef DEMTRACKD_PATH
#error "DEMTRACKD_PATH (the demtrackd binary) comes from tests/daemon/CMakeLists.txt"
#endif
#ifndef DEMTRACK_CLI_PATH
#error "DEMTRACK_CLI_PATH (the demtrack binary) comes from tests/daemon/CMakeLists.txt"
#endif

namespace demtrack::daemon {
namespace {

namespace fs = std::filesystem;

// Runs `argv` with stdout and stderr on a pipe whose read end is closed
// before the child starts, and SIGPIPE at its default action in the
// child (as a shell gives it), so the first write raises SIGPIPE unless
// the program ignores it. The exit code, or 128 + the signal.
int run_into_closed_pipe(const std::vector<std::string>& argv) {
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) return -1;
  ::close(fds[0]);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_adddup2(&fa, fds[1], STDOUT_FILENO);
  posix_spawn_file_actions_adddup2(&fa, fds[1], STDERR_FILENO);
  posix_spawn_file_actions_addopen(&fa, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  sigset_t defaults;
  sigemptyset(&defaults);
  sigaddset(&defaults, SIGPIPE);
  posix_spawnattr_setsigdefault(&attr, &defaults);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGDEF);
  std::vector<char*> args;
  args.reserve(argv.size() + 1);
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, args[0], &fa, &attr, args.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  posix_spawnattr_destroy(&attr);
  ::close(fds[1]);
  if (rc != 0) return -1;
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return -1;
}

class SigpipeTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("demtrack-sigpipe-" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  // A simulated station with no outputs; its status socket in dir_.
  std::string write_config(const std::string& extra = "") {
    std::string file = (dir_ / "station.toml").string();
    std::ofstream(file) << "[source]\nkind = \"simulated\"\n\n[simulation]\nseed = 3\n\n"
                           "[status]\nsocket = \""
                        << (dir_ / "status.sock").string() << "\"\nterminal = false\n"
                        << extra;
    return file;
  }
  fs::path dir_;
};

TEST_F(SigpipeTest, DemtrackdLogsIntoAPipeWhoseReaderLeft) {
  const std::string config = write_config();
  // Start-up logs at info level at once: the first line meets EPIPE.
  EXPECT_EQ(run_into_closed_pipe({DEMTRACKD_PATH, "-c", config, "--no-status-view", "--duration",
                                  "0.3", "--log-level", "info"}),
            0);
}

TEST_F(SigpipeTest, DemtrackPrintsIntoAPipeWhoseReaderLeft) {
  const std::string config = write_config();
  EXPECT_EQ(run_into_closed_pipe({DEMTRACK_CLI_PATH, "check-config", config}), 0);
}

TEST_F(SigpipeTest, RecordingToAFifoWhoseReaderLeavesStopsTheRecordingOnly) {
  const std::string fifo = (dir_ / "recording.mcap").string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const std::string config =
      write_config("\n[recording]\nenabled = true\npath = \"" + fifo + "\"\n");
  // The reader drains the FIFO until the daemon runs (the recording's
  // header is written by then), then leaves: the daemon's next write to
  // the FIFO is an EPIPE.
  std::atomic<bool> leave{false};
  std::thread reader([&] {
    const int fd = ::open(fifo.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) return;
    std::array<char, 4096> buf{};
    while (!leave.load()) {
      pollfd p{fd, POLLIN, 0};
      if (::poll(&p, 1, 10) > 0 && ::read(fd, buf.data(), buf.size()) <= 0) break;
    }
    ::close(fd);
  });
  test::Child daemon(
      {DEMTRACKD_PATH, "-c", config, "--no-status-view", "--duration", "2", "--log-level", "info"});
  ASSERT_TRUE(daemon.ok()) << daemon.error();
  // A failure guard only: the daemon says it runs within moments.
  const std::int64_t guard = test::monotonic_now_ns() + 30'000'000'000;
  while (daemon.err().find("demtrackd running") == std::string::npos &&
         test::monotonic_now_ns() < guard && daemon.pump(100)) {
  }
  leave.store(true);
  const int code = daemon.wait();
  // Had the daemon never opened the FIFO, the reader would still wait in
  // open(): a writer of our own lets it go.
  if (const int w = ::open(fifo.c_str(), O_WRONLY | O_NONBLOCK | O_CLOEXEC); w >= 0) ::close(w);
  reader.join();
  EXPECT_NE(daemon.err().find("demtrackd running"), std::string::npos) << daemon.err();
  EXPECT_EQ(code, 0) << daemon.err();
  EXPECT_NE(daemon.err().find("Broken pipe"), std::string::npos) << daemon.err();
  EXPECT_NE(daemon.err().find("demtrackd stopped: "), std::string::npos) << daemon.err();
}

}  // namespace
}  // namespace demtrack::daemon
