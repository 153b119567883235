// The messages a user meets first, through the real programs: each names
// its cause and, where there is one, what to do (issue: "messages that
// say what to do"). Matcher-in-words and `devices` with none found are in
// live_station_test.cpp and devices_command_test.cpp; the receiver that
// is not listening in status_view_test.cpp.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "daemon/status/status_server.hpp"
#include "subprocess_test_support.hpp"
#include "tests/source_root.hpp"

#ifndef DEMTRACKD_PATH
#error "DEMTRACKD_PATH and DEMTRACK_CLI_PATH come from tests/daemon/CMakeLists.txt"
#endif

namespace demtrack::daemon {
namespace {

namespace fs = std::filesystem;

class UserMessages : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("user-messages-" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(UserMessages, SimOutputInAMissingFolderNamesTheOsError) {
  const auto r = test::run_program(
      {DEMTRACK_CLI_PATH, "sim", "-o", "/nonexistent/x.mcap", "--duration", "0.1"});
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("/nonexistent/x.mcap for writing: No such file or directory"),
            std::string::npos)
      << r.err;
  EXPECT_EQ(r.err.find("no output"), std::string::npos) << r.err;
}

TEST_F(UserMessages, ReplayOfAFileThatIsNotMcapSaysSo) {
  const std::string readme = demtrack::test::source_root() + "/README.md";
  const auto r = test::run_program({DEMTRACK_CLI_PATH, "replay", readme});
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find(readme + ": not an MCAP file"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("demtrack.pipeline"), std::string::npos) << r.err;
}

TEST_F(UserMessages, EveryHelpListsItsExitCodes) {
  const auto top = test::run_program({DEMTRACK_CLI_PATH, "--help"});
  EXPECT_NE(top.out.find("lists its exit codes"), std::string::npos) << top.out;
  std::vector<std::string> subcommands;
  const auto list = top.out.find("Subcommands:");
  ASSERT_NE(list, std::string::npos) << top.out;
  std::istringstream lines(top.out.substr(list));
  for (std::string line; std::getline(lines, line);) {
    if (line.starts_with("  ") && line.size() > 2 && line[2] != ' ')
      subcommands.push_back(line.substr(2, line.find(' ', 2) - 2));
  }
  EXPECT_GE(subcommands.size(), 12U);
  for (const auto& c : subcommands) {
    const auto r = test::run_program({DEMTRACK_CLI_PATH, c, "--help"});
    EXPECT_NE(r.out.find("Exit codes: 0 "), std::string::npos) << c << ":\n" << r.out;
  }
  const auto d = test::run_program({DEMTRACKD_PATH, "--help"});
  EXPECT_NE(d.out.find("Exit codes: 0 clean shutdown"), std::string::npos) << d.out;
}

TEST_F(UserMessages, ASecondDemtrackdOnTheSameSocketIsRefused) {
  const std::string socket = (dir_ / "status.sock").string();
  std::string error;
  auto first = StatusServer::start(socket, error);  // stands for the running daemon
  ASSERT_NE(first, nullptr) << error;
  const std::string file = (dir_ / "second.toml").string();
  std::ofstream(file) << "[status]\nsocket = \"" << socket << "\"\nterminal = false\n";
  const auto r =
      test::run_program({DEMTRACKD_PATH, "-c", file, "--no-status-view", "--duration", "0.5"});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("another demtrackd is already running: it serves status at " + socket),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("sudo systemctl stop demtrackd"), std::string::npos) << r.err;
  // It refused before starting anything.
  EXPECT_EQ(r.err.find("demtrackd running"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace demtrack::daemon
