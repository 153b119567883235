// The real demtrackd and its recording (daemon/station/recording_files.hpp):
// a folder gets one timestamped file per session; an existing file is
// never truncated; a daemon killed with SIGKILL and started again keeps the
// killed session's file and recovers it beside itself; a recording that
// cannot be opened or written names the OS error in the log (at error
// level) and in the status, and tracking goes on.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include "daemon/station/recording_files.hpp"
#include "daemon/status/status_server.hpp"
#include "sim/mcap/mcap_reader.hpp"
#include "sim/mcap/mcap_recover.hpp"
#include "subprocess_test_support.hpp"

#ifndef DEMTRACKD_PATH
#error "DEMTRACKD_PATH (the demtrackd binary) comes from tests/daemon/CMakeLists.txt"
#endif

namespace demtrack::daemon {
namespace {

namespace fs = std::filesystem;

// A failure guard only: the daemon is up within moments.
constexpr std::int64_t kGuardNs = 30'000'000'000;

class DemtrackdRecording : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("demtrack-drec-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::permissions(dir_ / "locked", fs::perms::owner_all, ec);
    fs::remove_all(dir_, ec);
  }
  std::string socket() const { return (dir_ / "s.sock").string(); }
  // A simulated station recording to `path`, its status socket in dir_.
  std::string config(const std::string& path) const {
    std::string file = (dir_ / "station.toml").string();
    std::ofstream(file)
        << "[source]\nkind = \"simulated\"\n\n[recording]\nenabled = true\npath = \"" << path
        << "\"\n\n[status]\nsocket = \"" << socket() << "\"\nterminal = false\n";
    return file;
  }
  static bool wait_for_log(test::Child& c, const std::string& text) {
    const std::int64_t guard = test::monotonic_now_ns() + kGuardNs;
    while (c.err().find(text) == std::string::npos && test::monotonic_now_ns() < guard &&
           c.pump(50)) {
    }
    return c.err().find(text) != std::string::npos;
  }
  static std::vector<std::string> files_in(const fs::path& d) {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(d)) names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
  }
  // Runs the daemon until it says it runs, reads its status, lets it end.
  struct Run {
    int code = -1;
    std::string log;
    std::string status;
  };
  Run run_once(const std::string& cfg) const {
    Run r;
    test::Child d({DEMTRACKD_PATH, "-c", cfg, "--no-status-view", "--duration", "1.5"});
    if (!d.ok()) return r;
    if (wait_for_log(d, "status at ")) {
      // The first document is published on the main loop's first turn.
      const std::int64_t guard = test::monotonic_now_ns() + kGuardNs;
      while (r.status.find("\"recording\"") == std::string::npos &&
             test::monotonic_now_ns() < guard) {
        std::string why;
        r.status = fetch_status(socket(), why).value_or("(no status: " + why + ")");
        d.pump(20);
      }
    }
    r.code = d.wait();
    r.log = d.err();
    return r;
  }
  // Expects the failure `os_error` in the log at error level and in the status.
  static void expect_reported(const Run& r, const std::string& os_error) {
    EXPECT_EQ(r.code, 0) << r.log;  // tracking went on
    bool logged = false;
    std::istringstream lines(r.log);
    for (std::string l; std::getline(lines, l);) {
      if (l.find(" error ") != std::string::npos && l.find("recording") != std::string::npos &&
          l.find(os_error) != std::string::npos)
        logged = true;
    }
    EXPECT_TRUE(logged) << "no error-level line with " << os_error << " in:\n" << r.log;
    EXPECT_NE(r.status.find(os_error), std::string::npos) << r.status;
    EXPECT_NE(r.log.find("demtrackd stopped: "), std::string::npos) << r.log;
  }
  fs::path dir_;
};

TEST_F(DemtrackdRecording, FolderGetsATimestampedFilePerSession) {
  const std::string cfg = config((dir_ / "rec").string() + "/");
  const Run first = run_once(cfg);
  ASSERT_EQ(first.code, 0) << first.log;
  const Run second = run_once(cfg);
  ASSERT_EQ(second.code, 0) << second.log;
  const auto names = files_in(dir_ / "rec");
  ASSERT_EQ(names.size(), 2U);
  const std::string prefix = station_name() + "-";
  for (const auto& n : names) {
    // <station>-yyyymmddThhmmssZ[-N].mcap
    ASSERT_TRUE(n.starts_with(prefix)) << n;
    const std::string stamp = n.substr(prefix.size(), 16);
    EXPECT_EQ(stamp.find_first_not_of("0123456789"), 8U) << n;
    EXPECT_EQ(stamp[8], 'T') << n;
    EXPECT_EQ(stamp.substr(9, 6).find_first_not_of("0123456789"), std::string::npos) << n;
    EXPECT_EQ(stamp[15], 'Z') << n;
    EXPECT_TRUE(n.ends_with(".mcap")) << n;
    EXPECT_TRUE(mcap::inspect_file_ends((dir_ / "rec" / n).string()).finished) << n;
    EXPECT_NE(first.log.find("recording to "), std::string::npos) << first.log;
  }
  EXPECT_NE(first.status.find("\"active\":true"), std::string::npos) << first.status;
}

TEST_F(DemtrackdRecording, AnExistingFileIsKeptAndTheSessionGetsANumberedName) {
  const fs::path mine = dir_ / "session.mcap";
  std::ofstream(mine) << "yesterday's session";
  const Run r = run_once(config(mine.string()));
  ASSERT_EQ(r.code, 0) << r.log;
  std::ifstream f(mine, std::ios::binary);
  EXPECT_EQ(std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()),
            "yesterday's session");
  EXPECT_TRUE(mcap::inspect_file_ends((dir_ / "session-1.mcap").string()).finished) << r.log;
  EXPECT_NE(r.log.find("recording to " + (dir_ / "session-1.mcap").string()), std::string::npos)
      << r.log;
}

TEST_F(DemtrackdRecording, KilledSessionIsKeptAndRecoveredAtTheNextStart) {
  const std::string folder = (dir_ / "rec").string() + "/";
  const std::string cfg = config(folder);
  std::string killed;
  {
    test::Child d({DEMTRACKD_PATH, "-c", cfg, "--no-status-view"});
    ASSERT_TRUE(d.ok()) << d.error();
    ASSERT_TRUE(wait_for_log(d, "demtrackd running")) << d.err();
    const std::int64_t until = test::monotonic_now_ns() + 1'000'000'000;
    while (test::monotonic_now_ns() < until) d.pump(20);
    ASSERT_EQ(::kill(d.pid(), SIGKILL), 0);
    EXPECT_EQ(d.wait(), 128 + SIGKILL);
    const auto names = files_in(dir_ / "rec");
    ASSERT_EQ(names.size(), 1U);
    killed = (dir_ / "rec" / names[0]).string();
  }
  ASSERT_FALSE(mcap::inspect_file_ends(killed).finished);
  const auto killed_size = fs::file_size(killed);
  ASSERT_GT(killed_size, 0U);

  const Run again = run_once(cfg);  // what Restart=on-failure does
  ASSERT_EQ(again.code, 0) << again.log;
  EXPECT_EQ(fs::file_size(killed), killed_size) << "the killed session's file was changed";
  const std::string rebuilt = recovered_path_for(killed);
  EXPECT_NE(again.log.find(killed), std::string::npos) << again.log;
  EXPECT_NE(again.log.find("was never finished"), std::string::npos) << again.log;
  EXPECT_NE(again.log.find("to " + rebuilt), std::string::npos) << again.log;
  const mcap::Reader r = mcap::Reader::open_file(rebuilt);
  EXPECT_TRUE(r.ok()) << r.first_error();
  EXPECT_GT(r.read_all().size(), 100U);  // a second of a station is thousands of messages
  // The new session has a file of its own: killed, recovered, new.
  EXPECT_EQ(files_in(dir_ / "rec").size(), 3U);
}

TEST_F(DemtrackdRecording, MissingFolderIsEnoentInTheLogAndTheStatus) {
  const Run r = run_once(config((dir_ / "missing" / "session.mcap").string()));
  expect_reported(r, "No such file or directory (ENOENT)");
}

TEST_F(DemtrackdRecording, FolderWithoutWritePermissionIsEacces) {
  std::string path;
  if (::geteuid() != 0) {
    fs::create_directories(dir_ / "locked");
    fs::permissions(dir_ / "locked", fs::perms::owner_read | fs::perms::owner_exec);
    path = (dir_ / "locked" / "session.mcap").string();
  } else {
    // root writes anywhere permissions allow it; sysfs refuses new files even to root.
    path = "/sys/demtrack-recording-test.mcap";
    std::string why;
    int e = 0;
    if (mcap::FileOutput::open(path, why, mcap::OpenMode::create_new, &e) || e != EACCES)
      GTEST_SKIP() << "no EACCES for root here: " << why;
  }
  const Run r = run_once(config(path));
  expect_reported(r, "Permission denied (EACCES)");
}

TEST_F(DemtrackdRecording, FullDiskIsEnospcInTheLogAndTheStatus) {
  // /dev/full: every write fails with ENOSPC (a device is written as it is).
  const Run r = run_once(config("/dev/full"));
  expect_reported(r, "No space left on device (ENOSPC)");
}

}  // namespace
}  // namespace demtrack::daemon
