// `demtrack info` on generated recordings: what it lists for an intact
// file, and the offsets and exit code for a truncated or foreign one.
#include "daemon/cli/info_command.hpp"

#include <gtest/gtest.h>

#include <sstream>

#include "tests/daemon/replay_commands_fixture.hpp"

namespace demtrack::daemon {
namespace {

struct InfoCommand : test::RecordingFiles {
  int run(const std::string& file, std::string& out, std::string& err) {
    std::ostringstream o, e;
    const int rc = run_info({file}, o, e);
    out = o.str();
    err = e.str();
    return rc;
  }
};

TEST_F(InfoCommand, ListsAnIntactRecording) {
  const std::string p = write_recording("a.mcap");
  std::string out, err;
  ASSERT_EQ(run(p, out, err), 0) << err;
  EXPECT_EQ(err, "");
  // 101 packets of each device and 101 frames.
  EXPECT_NE(out.find("messages:    303\n"), std::string::npos) << out;
  EXPECT_NE(out.find("time range:  1000000000 … 2000000000 ns (1.000 s)"), std::string::npos);
  EXPECT_NE(out.find("/devices/usb:2639:0003:sn=T1/packets  [demtrack.packet.v1] schema "
                     "demtrack.Packet (demtrack.layout), 101 messages"),
            std::string::npos)
      << out;
  EXPECT_NE(out.find("/frames  [demtrack.frame.v1]"), std::string::npos);
  EXPECT_NE(out.find("devices:     2\n"), std::string::npos);
  EXPECT_NE(out.find("hid:5d70:0001:sn=G1  transport hid, codec 5dt-ultra, profile "
                     "5dt-ultra-14-right"),
            std::string::npos);
  EXPECT_NE(out.find("profiles/xsens-mti-usb.toml  [application/toml] 23 bytes"), std::string::npos)
      << out;
  EXPECT_NE(out.find("demtrack.pipeline\n    body.height = 1.8\n"), std::string::npos);
  EXPECT_NE(out.find("zstd"), std::string::npos);
  EXPECT_NE(out.find("integrity:   ok\n"), std::string::npos);
}

TEST_F(InfoCommand, TruncatedFileGivesOffsetsAndExitTwo) {
  const std::string full = write_recording("a.mcap");
  const std::string p = cut(full, 0.7, "cut.mcap");
  std::string out, err;
  ASSERT_EQ(run(p, out, err), 2);
  EXPECT_NE(out.find("summary:     missing"), std::string::npos);
  EXPECT_NE(out.find("integrity:   DAMAGED"), std::string::npos);
  EXPECT_NE(out.find("truncated at offset "), std::string::npos) << out;
  EXPECT_NE(err.find("cut.mcap: damaged: truncated at offset"), std::string::npos) << err;
  // The complete chunks before the cut are still counted.
  const auto at = out.find("messages:    ");
  ASSERT_NE(at, std::string::npos);
  const long n = std::stol(out.substr(at + 13));
  EXPECT_GT(n, 100);
  EXPECT_LT(n, 303);
}

TEST_F(InfoCommand, NotARecordingIsExitOne) {
  std::string out, err;
  EXPECT_EQ(run(path("missing.mcap"), out, err), 1);
  EXPECT_NE(err.find("missing.mcap: io"), std::string::npos) << err;
  std::ofstream(path("text.mcap")) << "hello, not an mcap file at all\n";
  EXPECT_EQ(run(path("text.mcap"), out, err), 1);
  EXPECT_NE(err.find("bad_magic"), std::string::npos) << err;
}

}  // namespace
}  // namespace demtrack::daemon
