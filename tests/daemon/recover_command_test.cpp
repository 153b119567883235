// `demtrack recover` on a recording cut mid-chunk: what it saves, what it
// says, and that the result is an intact file with the same messages.
#include "daemon/cli/recover_command.hpp"

#include <gtest/gtest.h>

#include <sstream>

#include "sim/mcap/mcap_reader.hpp"
#include "tests/daemon/replay_commands_fixture.hpp"

namespace demtrack::daemon {
namespace {

struct RecoverCommand : test::RecordingFiles {};

TEST_F(RecoverCommand, RebuildsACutRecording) {
  const std::string full = write_recording("s.mcap");
  const std::string p = cut(full, 0.6, "s-cut.mcap");
  std::ostringstream out, err;
  ASSERT_EQ(run_recover({p, ""}, out, err), 0) << err.str();
  const std::string o = out.str();
  const std::string rebuilt = path("s-cut.recovered.mcap");
  EXPECT_EQ(default_recover_output(p), rebuilt);
  EXPECT_NE(o.find("to " + rebuilt), std::string::npos) << o;
  EXPECT_NE(o.find("input readable up to offset "), std::string::npos) << o;
  EXPECT_NE(o.find("first: truncated at offset "), std::string::npos) << o;

  const auto r = mcap::Reader::open_file(rebuilt);
  EXPECT_TRUE(r.ok()) << r.first_error();
  EXPECT_TRUE(r.has_summary());
  const auto msgs = r.read_all();
  EXPECT_NE(o.find("saved " + std::to_string(msgs.size()) + " messages"), std::string::npos) << o;
  EXPECT_GT(msgs.size(), 100U);
  EXPECT_LT(msgs.size(), 303U);
  // The saved messages are the original's first ones, byte for byte.
  const auto orig = mcap::Reader::open_file(full).read_all();
  for (std::size_t i = 0; i < msgs.size(); ++i) ASSERT_EQ(msgs[i], orig[i]) << i;
  EXPECT_EQ(r.attachments().size(), 1U);
  // The recorder's own "demtrack.recording" and "demtrack.clock", and the
  // fixture's "demtrack.pipeline".
  ASSERT_EQ(r.metadata().size(), 3U);
  EXPECT_EQ(r.metadata()[0].metadata.name, "demtrack.recording");
  EXPECT_EQ(r.metadata()[1].metadata.name, "demtrack.clock");
  EXPECT_EQ(r.metadata()[2].metadata.name, "demtrack.pipeline");
}

TEST_F(RecoverCommand, IntactInputAndExplicitOutput) {
  const std::string full = write_recording("s.mcap");
  std::ostringstream out, err;
  ASSERT_EQ(run_recover({full, path("copy.mcap")}, out, err), 0) << err.str();
  EXPECT_NE(out.str().find("saved 303 messages"), std::string::npos) << out.str();
  EXPECT_NE(out.str().find("input was intact"), std::string::npos);
}

TEST_F(RecoverCommand, RefusesWhatItCannotRebuild) {
  std::ostringstream out, err;
  EXPECT_EQ(run_recover({path("none.mcap"), ""}, out, err), 1);
  EXPECT_NE(err.str().find("none.mcap: io"), std::string::npos) << err.str();
  const std::string full = write_recording("s.mcap");
  std::ostringstream e2;
  EXPECT_EQ(run_recover({full, full}, out, e2), 1);
  EXPECT_NE(e2.str().find("must differ"), std::string::npos);
  EXPECT_EQ(default_recover_output("x.bin"), "x.bin.recovered.mcap");
}

}  // namespace
}  // namespace demtrack::daemon
