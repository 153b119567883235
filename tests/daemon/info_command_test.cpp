// `demtrack info` on generated recordings: what it lists for an intact
// file, and the offsets and exit code for a truncated or foreign one.
#include "daemon/cli/info_command.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "sim/mcap/mcap_records.hpp"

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
  EXPECT_NE(out.find("/frames  [protobuf] schema demtrack.msg.Frame (protobuf)"), std::string::npos)
      << out;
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

TEST_F(InfoCommand, ChunkedFileWithoutSummaryIsIntactWithAWarning) {
  // Valid per the spec (the summary section is optional): one chunk with a
  // channel and a message, DataEnd, a footer naming no summary.
  using namespace demtrack::mcap;
  records::Bytes f(kMagic.begin(), kMagic.end());
  records::encode(f, Header{"", "other-writer"});
  records::Bytes inner;
  records::encode(inner, Channel{1, 0, "/t", "json", {}});
  const std::uint8_t payload[2] = {'{', '}'};
  records::encode_message(inner, 1, 0, 5, 5, payload);
  ChunkHeader h;
  h.message_start_time = h.message_end_time = 5;
  h.uncompressed_size = inner.size();
  records::encode_chunk(f, h, inner);
  records::encode_data_end(f, 0);
  records::encode(f, Footer{});
  f.insert(f.end(), kMagic.begin(), kMagic.end());
  const std::string p = path("no-summary.mcap");
  std::ofstream(p, std::ios::binary)
      .write(reinterpret_cast<const char*>(f.data()), static_cast<std::streamsize>(f.size()));
  std::string out, err;
  ASSERT_EQ(run(p, out, err), 0) << out << err;
  EXPECT_EQ(err, "");
  EXPECT_NE(out.find("messages:    1\n"), std::string::npos) << out;
  EXPECT_NE(out.find("warnings:    1\n  no_summary at offset "), std::string::npos) << out;
  EXPECT_NE(out.find("1 chunks found by scanning the data section"), std::string::npos) << out;
  EXPECT_NE(out.find("integrity:   ok\n"), std::string::npos) << out;
}

}  // namespace
}  // namespace demtrack::daemon
