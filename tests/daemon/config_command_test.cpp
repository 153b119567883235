// `demtrack check-config`: the shipped files pass (schema and pipeline),
// broken ones print every error and exit 1.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "daemon/cli/config_command.hpp"
#include "daemon/config/config_loader.hpp"
#include "daemon/station/config_pipeline.hpp"
#include "tests/source_root.hpp"

namespace demtrack::daemon {
namespace {

const std::string kConfigDir = demtrack::test::source_root() + "/daemon/config/";

struct Outcome {
  int code;
  std::string out, err;
};

Outcome check(const std::string& file) {
  std::ostringstream out, err;
  const int code = run_check_config({file, false}, out, err);
  return {code, out.str(), err.str()};
}

std::string write_temp(const std::string& name, const std::string& text) {
  const auto path = std::filesystem::temp_directory_path() / name;
  std::ofstream(path) << text;
  return path.string();
}

TEST(CheckConfig, DefaultConfigBuildsTheStandardStation) {
  const Outcome r = check(kConfigDir + "demtrackd.toml");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.out,
            kConfigDir + "demtrackd.toml: ok (source simulated, 9 device slots, 1 outputs)\n");
  EXPECT_EQ(r.err, "");
}

TEST(CheckConfig, LiveExampleBuildsEightSlotsWithSegmentOverrides) {
  const Outcome r = check(kConfigDir + "example-live.toml");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(
      r.out,
      kConfigDir + "example-live.toml: ok (source live, 8 device slots, 1 outputs, recording)\n");
  const auto loaded = load_config(kConfigDir + "example-live.toml");
  ASSERT_TRUE(loaded.config);
  std::string error;
  const auto pc = to_pipeline_config(*loaded.config, error);
  ASSERT_TRUE(pc) << error;
  ASSERT_EQ(pc->devices.size(), 8u);
  EXPECT_EQ(pc->output_period_ns, 8'333'333);  // 120 Hz
  const PipelineDevice& imu = pc->devices[3];
  EXPECT_EQ(imu.slot, "left_forearm_imu");
  ASSERT_FALSE(imu.profile.imus.empty());
  EXPECT_EQ(imu.profile.imus[0].segment, "left_forearm");
  EXPECT_EQ(imu.profile.match.serial, "03880002");
}

TEST(CheckConfig, ReplayExampleIsValid) {
  const Outcome r = check(kConfigDir + "example-replay.toml");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.out, kConfigDir + "example-replay.toml: ok (source replay, 2 outputs)\n");
}

TEST(CheckConfig, PrintsEveryErrorAndACount) {
  const std::string file = write_temp("demtrack-check-config-broken.toml",
                                      "[fusion]\noutput_rate_hz = 0\n[status]\ncolour = true\n");
  const Outcome r = check(file);
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(r.out, "");
  EXPECT_EQ(r.err, file +
                       ":2:18: key 'fusion.output_rate_hz': expected a number 1..1000, found 0\n" +
                       file +
                       ":4:1: key 'status.colour': unknown key; expected one of: socket, terminal, "
                       "rate_hz\n" +
                       file + ": 2 errors\n");
  std::filesystem::remove(file);
}

TEST(CheckConfig, PipelineProblemsAreErrorsToo) {
  // Valid schema, but the custom station has a segment the skeleton has no joint for.
  const std::string file = write_temp("demtrack-check-config-pipeline.toml",
                                      "[simulation]\n[[simulation.device]]\nslot = \"h\"\nkind = "
                                      "\"xsens_usb\"\nsegment = \"head\"\n");
  const Outcome r = check(file);
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.err.find(file + ": pipeline: "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(file + ": 1 error\n"), std::string::npos) << r.err;
  std::filesystem::remove(file);
}

// A directory used to read as an empty file: "ok (source simulated, ... 0 outputs)".
TEST(CheckConfig, ADirectoryIsRefused) {
  const Outcome r = check("/tmp");
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(r.out, "");
  EXPECT_EQ(r.err, "/tmp:0:0: not a regular file (a directory)\n/tmp: 1 error\n");
}

// /dev/zero used to be read until memory ran out.
TEST(CheckConfig, ADeviceIsRefusedWithoutReadingIt) {
  const Outcome r = check("/dev/zero");
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(r.err, "/dev/zero:0:0: not a regular file (a character device)\n/dev/zero: 1 error\n");
}

TEST(CheckConfig, AFileOverTheCapIsRefused) {
  // Valid TOML (a comment) one byte over 1 MiB.
  const std::string file =
      write_temp("demtrack-check-config-huge.toml", "#" + std::string((1U << 20U) - 1, 'x') + "\n");
  const Outcome r = check(file);
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(r.err, file + ":0:0: larger than 1 MiB (1048577 bytes)\n" + file + ": 1 error\n");
  std::filesystem::remove(file);
}

// A socket path longer than sun_path used to pass; the daemon then only
// warned and served no status.
TEST(CheckConfig, SocketPathsMustFitSunPath) {
  const std::string long_path = "/tmp/" + std::string(300, 's') + ".sock";
  const std::string file =
      write_temp("demtrack-check-config-socket.toml",
                 "[status]\nsocket = \"" + long_path +
                     "\"\n\n[[output.dem_stream]]\nunix_path = \"" + long_path + "\"\n");
  const Outcome r = check(file);
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(r.err, file +
                       ":2:10: key 'status.socket': expected a Unix socket path of at most 107 "
                       "bytes (sun_path), found 310 bytes\n" +
                       file +
                       ":5:13: key 'output.dem_stream[0].unix_path': expected a Unix socket path "
                       "of at most 107 bytes (sun_path), found 310 bytes\n" +
                       file + ": 2 errors\n");
  std::filesystem::remove(file);
}

TEST(CheckConfig, UnreadableFile) {
  const Outcome r = check("/nonexistent/x.toml");
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(r.err, "/nonexistent/x.toml:0:0: cannot open file\n/nonexistent/x.toml: 1 error\n");
}

}  // namespace
}  // namespace demtrack::daemon
