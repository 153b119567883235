// The recording sink closes chunks by age. Live, age is wall time, so a
// pause in the producer closes the open chunk (what bounds a crash's
// loss). Offline (`chunk_age_on_record_time`, what `demtrack sim` uses),
// age is the records' own time, so the bytes do not depend on how fast or
// loaded the machine is: the same seed gives the same file.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

#include "daemon/station/recording_sink.hpp"
#include "fusion/skeleton.hpp"
#include "sim/mcap/mcap_reader.hpp"
#include "tests/daemon/replay_commands_fixture.hpp"

namespace demtrack::daemon {
namespace {

struct ChunkClock : test::RecordingFiles {
  /// 200 packets 1 ms apart in record time; the producer pauses 120 ms
  /// (more than the 50 ms chunk age) after every 50th when `pause`.
  std::string record(const std::string& name, bool on_record_time, bool pause) const {
    RecordingOptions ro;
    ro.path = path(name);
    ro.chunk_age_on_record_time = on_record_time;
    ro.clock = mcap::ClockMapping{0, 1'798'000'000'000'000'000};  // fixed log times
    std::string error;
    const auto skeleton = skel::Skeleton::from_measurements({});
    auto sink = RecordingSink::open(ro, skeleton, error);
    EXPECT_TRUE(sink) << error;
    if (!sink) return {};
    EXPECT_TRUE(sink->write_header(PipelineConfig{}, {}, {}, {}, 1'000'000'000, error)) << error;
    for (int k = 0; k < 200; ++k) {
      Packet p;
      p.device_id = "usb:2639:0003:sn=T1";
      p.transport = Transport::usb;
      p.kind = PacketKind::usb_in;
      p.t_ns = 1'000'000'000 + k * 1'000'000LL;
      p.seq = static_cast<std::uint64_t>(k);
      p.bytes.assign(32, static_cast<std::uint8_t>(k));
      sink->packet(p);
      if (pause && k % 50 == 49) std::this_thread::sleep_for(std::chrono::milliseconds(120));
    }
    sink->close();
    EXPECT_TRUE(sink->status().error.empty()) << sink->status().error;
    std::ifstream in(ro.path, std::ios::binary);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }
};

TEST_F(ChunkClock, OnRecordTimeTheBytesDoNotDependOnTheProducersPace) {
  const std::string steady = record("steady.mcap", true, false);
  const std::string paused = record("paused.mcap", true, true);
  ASSERT_FALSE(steady.empty());
  EXPECT_TRUE(steady == paused) << "sizes " << steady.size() << " and " << paused.size();
  // 200 ms of record time: chunks closed by record age, every one readable.
  const auto reader = mcap::Reader::open_file(path("paused.mcap"));
  ASSERT_TRUE(reader.ok()) << reader.first_error();
  EXPECT_EQ(reader.read_all().size(), 200U);
}

TEST_F(ChunkClock, OnWallTimeAPauseClosesTheOpenChunk) {
  // The live default: the pauses close chunks the steady run keeps open,
  // so the two files differ (the crash-loss bound at work).
  const std::string steady = record("steady.mcap", false, false);
  const std::string paused = record("paused.mcap", false, true);
  ASSERT_FALSE(steady.empty());
  EXPECT_FALSE(steady == paused);
  const auto reader = mcap::Reader::open_file(path("paused.mcap"));
  ASSERT_TRUE(reader.ok()) << reader.first_error();
  EXPECT_EQ(reader.read_all().size(), 200U);
}

}  // namespace
}  // namespace demtrack::daemon
