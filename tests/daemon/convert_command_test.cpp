// `demtrack convert`: an older (v1) recording becomes the current format
// — protobuf channels, wall-clock log times — replays to the very same
// frames, and never overwrites a file.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "daemon/cli/convert_command.hpp"
#include "daemon/station/recording_sink.hpp"
#include "fusion/skeleton.hpp"
#include "sim/mcap/mcap_reader.hpp"
#include "sim/recording/recording.hpp"
#include "sim/recording/replay_source.hpp"
#include "tests/daemon/replay_commands_fixture.hpp"
#include "tests/source_root.hpp"

namespace demtrack::daemon {
namespace {

namespace fs = std::filesystem;

constexpr std::int64_t kWall = 1'798'000'000'000'000'000;  // some instant of 2026

std::string golden(const char* name) {
  return demtrack::test::source_root() + "/tests/golden/data/" + name + ".mcap";
}

std::vector<mcap::FrameRecord> replay(const std::string& file) {
  sim::ReplayOptions ro;
  ro.speed = 0;
  std::string error;
  auto src = sim::ReplaySource::open_file(file, ro, error);
  EXPECT_TRUE(src) << error;
  std::vector<mcap::FrameRecord> out;
  if (!src) return out;
  const skel::Skeleton skeleton = skel::Skeleton::from_measurements({});
  src->run([&](const fusion::Frame& f) { out.push_back(to_frame_record(f, skeleton)); });
  return out;
}

std::span<const std::uint8_t> bytes_of(const std::string& s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

struct Convert : test::RecordingFiles {
  int run(const std::string& in, const std::string& out_file, std::string& out, std::string& err,
          std::optional<std::int64_t> wall = kWall) const {
    ConvertCommandOptions o;
    o.input = in;
    o.output = out_file;
    o.wall_clock_ns = wall;
    std::ostringstream so, se;
    const int rc = run_convert(o, so, se);
    out = so.str();
    err = se.str();
    return rc;
  }
};

TEST_F(Convert, AGoldenRecordingReplaysToTheSameFramesAfterConversion) {
  const std::string in = golden("station_calibrated");
  const std::string converted = path("converted.mcap");
  std::string out, err;
  ASSERT_EQ(run(in, converted, out, err), 0) << err;
  EXPECT_NE(out.find("converted "), std::string::npos) << out;

  const mcap::Reader r = mcap::Reader::open_file(converted);
  ASSERT_TRUE(r.ok()) << r.first_error();
  for (const auto& [id, c] : r.channels()) {
    const bool packets = c.topic.ends_with("/packets");
    EXPECT_EQ(c.message_encoding, packets ? "demtrack.packet.v1" : "protobuf") << c.topic;
  }
  std::string why;
  const auto clock = mcap::read_clock(r, why);
  ASSERT_TRUE(clock) << why;
  const mcap::Reader old = mcap::Reader::open_file(in);
  // --wall-clock is the first message's wall time.
  EXPECT_EQ(r.summary()->statistics->message_start_time, static_cast<std::uint64_t>(kWall));
  EXPECT_EQ(clock->offset_ns(),
            kWall - static_cast<std::int64_t>(old.summary()->statistics->message_start_time));
  EXPECT_EQ(r.summary()->statistics->message_count, old.summary()->statistics->message_count);

  const auto before = replay(in);
  const auto after = replay(converted);
  ASSERT_GT(before.size(), 100U);
  ASSERT_EQ(after.size(), before.size());
  for (std::size_t i = 0; i < before.size(); ++i) ASSERT_EQ(after[i], before[i]) << "frame " << i;
}

TEST_F(Convert, EveryV1ChannelIsRewrittenAsProtobufWithTheSameValues) {
  // A v1 file as older versions wrote it: v1 layouts, JSON /events and /tf.
  const std::string in = path("old.mcap");
  ImuSample imu;
  imu.device_id = "imu0";
  imu.host_ns = 2'000'000'000;
  imu.gyro = Eigen::Vector3d(0.5, -0.25, 1e-9);
  imu.orientation = Eigen::Quaterniond(0.5, 0.5, -0.5, 0.5);
  GloveSample glove;
  glove.device_id = "glove0";
  glove.host_ns = 2'000'000'001;
  glove.set(GloveSensor::index_near, 100, 100 / 4096.0);
  const mcap::FrameRecord frame{2'000'000'002,
                                {{"hips", {0.1, 0.2, 0.3, 0, 0, 0}, {1, 2, 3, 0, 0, 0}, 0x101}}};
  {
    auto w = mcap::Writer::open_file(in, mcap::WriterOptions{});
    const auto layout = w->add_schema("demtrack.Frame", "demtrack.layout", "v1");
    const auto c_imu = w->add_channel(layout, "/devices/imu0/imu", "demtrack.imu_sample.v1",
                                      {{"device_id", "imu0"}});
    const auto c_glove = w->add_channel(layout, "/devices/glove0/glove", "demtrack.glove_sample.v1",
                                        {{"device_id", "glove0"}});
    const auto c_frames = w->add_channel(layout, "/frames", "demtrack.frame.v1");
    const auto c_events = w->add_channel(0, "/events", "json");
    const auto c_tf = w->add_channel(0, "/tf", "json");
    const auto c_other = w->add_channel(0, "/someone_elses", "cbor");
    const auto t = [](std::int64_t ns) { return static_cast<std::uint64_t>(ns); };
    w->write_message(c_imu, 0, t(imu.host_ns), t(imu.host_ns), mcap::encode_imu_sample_v1(imu), 0);
    w->write_message(c_glove, 0, t(glove.host_ns), t(glove.host_ns),
                     mcap::encode_glove_sample_v1(glove), 0);
    w->write_message(c_frames, 0, t(frame.t_ns), t(frame.t_ns), mcap::encode_frame_v1(frame), 0);
    const std::string event =
        R"({"t_ns":2000000003,"kind":"state","source":"calibration","message":"start standard"})";
    w->write_message(c_events, 0, 2'000'000'003, 2'000'000'003, bytes_of(event), 0);
    const std::string tf =
        R"({"transforms":[{"timestamp":{"sec":2,"nsec":4},"parent_frame_id":"world","child_frame_id":"hips","translation":{"x":0,"y":0,"z":1},"rotation":{"x":0,"y":0,"z":0,"w":1}},)"
        R"({"timestamp":{"sec":2,"nsec":4},"parent_frame_id":"hips","child_frame_id":"spine","translation":{"x":0,"y":0,"z":0.25},"rotation":{"x":0,"y":0,"z":0,"w":1}}]})";
    w->write_message(c_tf, 0, 2'000'000'004, 2'000'000'004, bytes_of(tf), 0);
    w->write_message(c_other, 0, 2'000'000'005, 2'000'000'005, bytes_of("x"), 0);
    ASSERT_TRUE(w->close());
  }
  std::string out, err;
  ASSERT_EQ(run(in, path("new.mcap"), out, err), 0) << err;
  EXPECT_NE(out.find("left out 0 undecodable message(s) and 1 unknown channel(s)"),
            std::string::npos)
      << out;
  const mcap::Reader r = mcap::Reader::open_file(path("new.mcap"));
  ASSERT_TRUE(r.ok()) << r.first_error();
  std::map<std::string, int> seen;
  const std::int64_t offset = kWall - imu.host_ns;
  r.for_each_message(mcap::Order::log_time, [&](const mcap::MessageRef& m) {
    const std::string& topic = m.channel->topic;
    ++seen[topic];
    EXPECT_EQ(m.channel->message_encoding, "protobuf") << topic;
    std::string why;
    if (topic == "/devices/imu0/imu") {
      const auto back = mcap::decode_imu_sample("protobuf", m.data, "imu0", why);
      EXPECT_TRUE(back && back->gyro == imu.gyro &&
                  back->orientation->coeffs() == imu.orientation->coeffs() &&
                  back->host_ns == imu.host_ns)
          << why;
      EXPECT_EQ(m.log_time, static_cast<std::uint64_t>(imu.host_ns + offset));
    } else if (topic == "/devices/glove0/glove") {
      const auto back = mcap::decode_glove_sample("protobuf", m.data, "glove0", why);
      EXPECT_TRUE(back && back->present == glove.present && back->raw == glove.raw) << why;
    } else if (topic == "/frames") {
      EXPECT_EQ(mcap::decode_frame("protobuf", m.data, why), frame) << why;
    } else if (topic == "/events") {
      EXPECT_EQ(mcap::decode_event("protobuf", m.data, why),
                (mcap::EventRecord{2'000'000'003, mcap::EventKind::state, "calibration",
                                   "start standard"}))
          << why;
    }
    return true;
  });
  EXPECT_EQ(seen, (std::map<std::string, int>{{"/agent/bones", 1},
                                              {"/agent/root_pose", 1},
                                              {"/devices/glove0/glove", 1},
                                              {"/devices/imu0/imu", 1},
                                              {"/events", 1},
                                              {"/frames", 1},
                                              {"/tf", 1}}));
}

TEST_F(Convert, NeverOverwritesAFileAndRefusesACurrentRecording) {
  const std::string taken = path("taken.mcap");
  std::ofstream(taken) << "what the trainee recorded yesterday";
  std::string out, err;
  EXPECT_EQ(run(golden("station_session"), taken, out, err), 1);
  EXPECT_NE(err.find("File exists (EEXIST)"), std::string::npos) << err;
  std::ifstream f(taken);
  std::stringstream s;
  s << f.rdbuf();
  EXPECT_EQ(s.str(), "what the trainee recorded yesterday");

  const std::string once = path("once.mcap");
  ASSERT_EQ(run(golden("station_session"), once, out, err), 0) << err;
  EXPECT_EQ(run(once, path("twice.mcap"), out, err), 1);
  EXPECT_NE(err.find("already in the current format"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(path("twice.mcap")));  // the refused output is not left behind
}

TEST_F(Convert, WithoutAWallClockTheInputsModificationTimeDatesItsLastMessage) {
  const std::string in = path("copy.mcap");
  fs::copy_file(golden("station_session"), in);
  const auto mtime = fs::file_time_type::clock::now() - std::chrono::hours(24);
  fs::last_write_time(in, mtime);
  std::string out, err;
  ASSERT_EQ(run(in, path("dated.mcap"), out, err, std::nullopt), 0) << err;
  EXPECT_NE(out.find("estimated from the input's modification time"), std::string::npos) << out;
  const mcap::Reader r = mcap::Reader::open_file(path("dated.mcap"));
  ASSERT_TRUE(r.ok()) << r.first_error();
  const auto end_ns = static_cast<std::int64_t>(r.summary()->statistics->message_end_time);
  const auto want = std::chrono::duration_cast<std::chrono::nanoseconds>(
                        std::chrono::file_clock::to_sys(mtime).time_since_epoch())
                        .count();
  EXPECT_EQ(end_ns, want);
}

}  // namespace
}  // namespace demtrack::daemon
