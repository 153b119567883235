// The real demtrackd binary on broken configuration files: every one must
// exit 1 with exactly the loader's messages on stderr (file:line:col, the
// dotted key, what was expected) and the error count; a good file with
// --duration 0.5 must run and exit 0.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "subprocess_test_support.hpp"

#ifndef DEMTRACKD_PATH
#error "DEMTRACKD_PATH (the demtrackd binary) comes from tests/daemon/CMakeLists.txt"
#endif

namespace demtrack::daemon {
namespace {

namespace fs = std::filesystem;

struct Broken {
  const char* name;
  const char* text;
  /// Expected stderr lines before the count; "@" stands for the file's path.
  std::vector<std::string> errors;
};

class DemtrackdConfigErrors : public ::testing::TestWithParam<Broken> {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("demtrackd-config-" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

std::string replace_at(std::string s, const std::string& path) {
  for (std::size_t i = s.find('@'); i != std::string::npos; i = s.find('@', i + path.size())) {
    s.replace(i, 1, path);
  }
  return s;
}

TEST_P(DemtrackdConfigErrors, ExitsOneWithTheExactMessages) {
  const std::string file = (dir_ / (std::string(GetParam().name) + ".toml")).string();
  std::ofstream(file) << GetParam().text;
  const auto r =
      test::run_program({DEMTRACKD_PATH, "-c", file, "--no-status-view", "--duration", "0.5"});
  std::string want;
  for (const auto& e : GetParam().errors) want += replace_at(e, file) + "\n";
  want += "demtrackd: " + std::to_string(GetParam().errors.size()) + " error(s) in " + file + "\n";
  EXPECT_EQ(r.err, want);
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(r.out, "");
}

const Broken kBroken[] = {
    {"unknown_key",
     "[source]\nkind = \"simulated\"\n\n[fusion]\noutput_rate_hz = 100\nhold = 3\n",
     {"@:6:1: key 'fusion.hold': unknown key; expected one of: output_rate_hz, output_delay_ms, "
      "hold_ms, decay_ms, joint_limits, joint_heading"}},
    {"wrong_type",
     "[simulation]\nseed = \"one\"\n",
     {"@:2:8: key 'simulation.seed': expected an integer 0..9223372036854775807, found a string"}},
    {"bad_enum",
     "[source]\nkind = \"usb\"\n",
     {"@:2:8: key 'source.kind': 'usb' is not valid; expected one of: simulated, live, replay"}},
    {"live_without_device",
     "[source]\nkind = \"live\"\n",
     {"@:0:0: key 'device': missing; source kind \"live\" needs at least one [[device]]"}},
    {"rate_out_of_range",
     "[fusion]\noutput_rate_hz = 5000\n",
     {"@:2:18: key 'fusion.output_rate_hz': expected a number 1..1000, found 5000"}},
    {"toml_syntax",
     "[user]\nname = \"a\n",
     {"@:2:10: TOML syntax: Error while parsing string: unescaped control characters other than "
      "TAB (U+0009) are explicitly prohibited"}},
    {"two_errors",
     "[[output.vmc]]\nport = 0\nmode = \"viewer\"\n",
     {"@:2:8: key 'output.vmc[0].port': expected an integer 1..65535, found 0",
      "@:3:8: key 'output.vmc[0].mode': 'viewer' is not valid; expected one of: performer, "
      "assistant"}},
};

INSTANTIATE_TEST_SUITE_P(Broken, DemtrackdConfigErrors, ::testing::ValuesIn(kBroken),
                         [](const auto& p) { return std::string(p.param.name); });

// What is not a configuration file is refused before anything runs: a
// directory used to run as an empty configuration (no outputs), /dev/zero
// was read until memory ran out.
TEST(DemtrackdConfigFile, ADirectoryIsRefused) {
  const auto r =
      test::run_program({DEMTRACKD_PATH, "-c", "/tmp", "--no-status-view", "--duration", "0.5"});
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(r.err, "/tmp:0:0: not a regular file (a directory)\ndemtrackd: 1 error(s) in /tmp\n");
}

TEST(DemtrackdConfigFile, ACharacterDeviceIsRefusedWithoutReadingIt) {
  const auto r = test::run_program(
      {DEMTRACKD_PATH, "-c", "/dev/zero", "--no-status-view", "--duration", "0.5"});
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(r.err,
            "/dev/zero:0:0: not a regular file (a character device)\ndemtrackd: 1 error(s) in "
            "/dev/zero\n");
}

// A status socket path sun_path cannot hold is a configuration error, not
// a warning at run time and no status.
TEST(DemtrackdConfigFile, AStatusSocketPathLongerThanSunPathIsAnError) {
  const fs::path dir =
      fs::temp_directory_path() / ("demtrackd-socket-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string file = (dir / "socket.toml").string();
  std::ofstream(file) << "[status]\nsocket = \"/tmp/" << std::string(295, 's') << "\"\n";
  const auto r =
      test::run_program({DEMTRACKD_PATH, "-c", file, "--no-status-view", "--duration", "0.5"});
  fs::remove_all(dir);
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(r.err, file +
                       ":2:10: key 'status.socket': expected a Unix socket path of at most 107 "
                       "bytes (sun_path), found 300 bytes\ndemtrackd: 1 error(s) in " +
                       file + "\n");
}

TEST(DemtrackdConfigFile, AFileOverTheCapIsRefusedWithoutReadingIt) {
  const fs::path dir = fs::temp_directory_path() / ("demtrackd-huge-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string file = (dir / "huge.toml").string();
  // Valid TOML (a comment) one byte over 1 MiB.
  std::ofstream(file) << "#" << std::string((1U << 20U) - 1, 'x') << "\n";
  const auto r =
      test::run_program({DEMTRACKD_PATH, "-c", file, "--no-status-view", "--duration", "0.5"});
  fs::remove_all(dir);
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(r.err, file + ":0:0: larger than 1 MiB (1048577 bytes)\ndemtrackd: 1 error(s) in " +
                       file + "\n");
}

// The same drills through `demtrack check-config`, which used to say
// "ok ... 0 outputs" for a directory and pass a socket path sun_path
// cannot hold.
TEST(DemtrackCheckConfig, ADirectoryADeviceAndALongSocketPathAreErrors) {
  const auto dir_result = test::run_program({DEMTRACK_CLI_PATH, "check-config", "/tmp"});
  EXPECT_EQ(dir_result.code, 1);
  EXPECT_EQ(dir_result.out.find("ok"), std::string::npos) << dir_result.out;
  EXPECT_NE(dir_result.err.find("/tmp:0:0: not a regular file (a directory)"), std::string::npos)
      << dir_result.err;

  const auto dev_result = test::run_program({DEMTRACK_CLI_PATH, "check-config", "/dev/zero"});
  EXPECT_EQ(dev_result.code, 1);
  EXPECT_NE(dev_result.err.find("/dev/zero:0:0: not a regular file (a character device)"),
            std::string::npos)
      << dev_result.err;

  const fs::path dir = fs::temp_directory_path() / ("demtrack-check-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string file = (dir / "socket.toml").string();
  std::ofstream(file) << "[status]\nsocket = \"/tmp/" << std::string(295, 's') << "\"\n";
  const auto sock_result = test::run_program({DEMTRACK_CLI_PATH, "check-config", file});
  fs::remove_all(dir);
  EXPECT_EQ(sock_result.code, 1);
  EXPECT_NE(sock_result.err.find(file + ":2:10: key 'status.socket': expected a Unix socket path "
                                        "of at most 107 bytes (sun_path), found 300 bytes"),
            std::string::npos)
      << sock_result.err;
}

TEST(DemtrackdGoodConfig, RunsForTheDurationAndExitsZero) {
  const fs::path dir = fs::temp_directory_path() / ("demtrackd-good-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string file = (dir / "good.toml").string();
  // No outputs; the status socket in the temp dir, not the user's runtime dir.
  std::ofstream(file) << "[source]\nkind = \"simulated\"\n\n[simulation]\nseed = 2\n\n"
                         "[status]\nsocket = \""
                      << (dir / "status.sock").string() << "\"\nterminal = false\n";
  const std::int64_t t0 = test::monotonic_now_ns();
  const auto r = test::run_program(
      {DEMTRACKD_PATH, "-c", file, "--no-status-view", "--duration", "0.5", "--log-level", "info"});
  const double took_s = static_cast<double>(test::monotonic_now_ns() - t0) * 1e-9;
  fs::remove_all(dir);
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("demtrackd running: simulated source"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("demtrackd stopped: "), std::string::npos) << r.err;
  // It ran (not an instant exit) and stopped on its own (not at a test timeout).
  EXPECT_GE(took_s, 0.5);
  EXPECT_LT(took_s, 30.0);
}

}  // namespace
}  // namespace demtrack::daemon
