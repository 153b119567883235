// The recording layer: message encodings round trip exactly, channels and
// their metadata follow the conventions, Foxglove JSON is well-formed,
// bad values are rejected, and a failed disk stops only the recording.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "sim/mcap/mcap_reader.hpp"
#include "sim/recording/recording.hpp"

namespace demtrack::mcap {
namespace {

Packet sample_packet() {
  Packet p;
  p.device_id = "can0:0x123";
  p.transport = Transport::can;
  p.kind = PacketKind::can_fd;
  p.t_ns = 123'456'789'012;
  p.seq = 0xFFFF'FFFF'0000'0001ULL;
  p.can_id = 0x123 | kCanEffFlag;
  p.can_flags = 0x01;
  p.endpoint = 0;
  p.bytes = {0xDE, 0xAD, 0xBE, 0xEF, 0x00, 0x7F};
  return p;
}

void expect_same(const Packet& a, const Packet& b) {
  EXPECT_EQ(a.device_id, b.device_id);
  EXPECT_EQ(a.transport, b.transport);
  EXPECT_EQ(a.kind, b.kind);
  EXPECT_EQ(a.t_ns, b.t_ns);
  EXPECT_EQ(a.seq, b.seq);
  EXPECT_EQ(a.can_id, b.can_id);
  EXPECT_EQ(a.can_flags, b.can_flags);
  EXPECT_EQ(a.endpoint, b.endpoint);
  EXPECT_EQ(a.bytes, b.bytes);
}

TEST(McapRecording, PacketEncodingRoundTripsAndRejectsDamage) {
  const Packet p = sample_packet();
  const auto b = encode_packet(p);
  EXPECT_EQ(b.size(), 32U + p.bytes.size());
  std::string err;
  const auto back = decode_packet(b, p.device_id, err);
  ASSERT_TRUE(back) << err;
  expect_same(*back, p);
  for (std::size_t n = 0; n < b.size(); ++n) {
    EXPECT_FALSE(decode_packet(std::span(b.data(), n), "x", err)) << n;
  }
  auto bad = b;
  bad[0] = 2;
  EXPECT_FALSE(decode_packet(bad, "x", err));
  EXPECT_NE(err.find("version 2"), std::string::npos);
  bad = b;
  bad[2] = 99;  // kind
  EXPECT_FALSE(decode_packet(bad, "x", err));
}

TEST(McapRecording, ImuSampleEncodingRoundTripsBitExactly) {
  ImuSample s;
  s.device_id = "imu7";
  s.sensor = 3;
  s.host_ns = 42;
  s.device_ns = -5;
  s.counter = 77;
  s.gyro = Eigen::Vector3d(0.1, -0.2, 1e-300);
  s.accel = Eigen::Vector3d(0, 0, 9.80665);
  s.mag = Eigen::Vector3d(20.5, -3, 40);
  s.mag_unit = MagUnit::normalized;
  s.orientation = Eigen::Quaterniond(0.5, 0.5, -0.5, 0.5);
  s.delta_v = Eigen::Vector3d(1, 2, 3);
  s.frame = EarthFrame::ned;
  s.status.orientation_valid = true;
  s.status.clipping_gyro = true;
  s.status.raw = 0xABCD1234;
  std::string err;
  const auto b = encode_imu_sample(s);
  const auto back = decode_imu_sample(b, "imu7", err);
  ASSERT_TRUE(back) << err;
  EXPECT_EQ(encode_imu_sample(*back), b);
  EXPECT_EQ(*back->gyro, *s.gyro);
  EXPECT_EQ(back->orientation->coeffs(), s.orientation->coeffs());
  EXPECT_FALSE(back->free_accel.has_value());
  EXPECT_FALSE(back->delta_q.has_value());
  EXPECT_EQ(back->frame, EarthFrame::ned);
  EXPECT_EQ(back->mag_unit, MagUnit::normalized);
  EXPECT_TRUE(back->status.orientation_valid);
  EXPECT_TRUE(back->status.clipping_gyro);
  EXPECT_FALSE(back->status.clipping_acc);
  EXPECT_EQ(back->status.raw, 0xABCD1234U);
  EXPECT_EQ(*back->device_ns, -5);
  for (std::size_t n = 0; n < b.size(); ++n)
    EXPECT_FALSE(decode_imu_sample(std::span(b.data(), n), "x", err)) << n;
}

TEST(McapRecording, GloveSampleAndFrameEncodingsRoundTrip) {
  GloveSample g;
  g.device_id = "glove0";
  g.host_ns = 99;
  g.hand = Hand::left;
  g.counter = 5;
  g.set(GloveSensor::index_near, 1234, 1234 / 4096.0);
  g.set(GloveSensor::wrist_roll, -3, -3);
  std::string err;
  const auto gb = encode_glove_sample(g);
  const auto gback = decode_glove_sample(gb, "glove0", err);
  ASSERT_TRUE(gback) << err;
  EXPECT_EQ(gback->present, g.present);
  EXPECT_EQ(gback->raw, g.raw);
  EXPECT_EQ(gback->normalized, g.normalized);
  EXPECT_EQ(gback->hand, Hand::left);
  EXPECT_FALSE(gback->device_ns.has_value());
  EXPECT_EQ(*gback->counter, 5U);

  FrameRecord f;
  f.t_ns = 1'000;
  f.joints.push_back({"wrist", {0.1, 0.2, 0.3, 0.01, 0.02, 0.03}, {1, 2, 3, 4, 5, 6}, 7});
  f.joints.push_back({"index_tip", {}, {}, 0});
  const auto fb = encode_frame(f);
  const auto fback = decode_frame(fb, err);
  ASSERT_TRUE(fback) << err;
  EXPECT_EQ(*fback, f);
  for (std::size_t n = 0; n < fb.size(); ++n)
    EXPECT_FALSE(decode_frame(std::span(fb.data(), n), err)) << n;
  // A joint count that cannot fit is refused before any allocation.
  auto lie = fb;
  lie[4] = lie[5] = lie[6] = lie[7] = 0xFF;
  EXPECT_FALSE(decode_frame(lie, err));
  EXPECT_NE(err.find("cannot fit"), std::string::npos);
}

TEST(McapRecording, FrameTransformsJsonIsFoxgloveShaped) {
  const Transform t[] = {
      {"world", "torso", Eigen::Vector3d(0, 0.5, 1.25), Eigen::Quaterniond::Identity()},
      {"torso", "arm \"r\"", Eigen::Vector3d(0.1, 0, 0), Eigen::Quaterniond(0, 1, 0, 0)}};
  const auto json = frame_transforms_json(3'000'000'123, t);
  ASSERT_TRUE(json);
  EXPECT_EQ(*json,
            "{\"transforms\":[{\"timestamp\":{\"sec\":3,\"nsec\":123},\"parent_frame_id\":"
            "\"world\",\"child_frame_id\":"
            "\"torso\",\"translation\":{\"x\":0.0,\"y\":0.5,\"z\":1.25},\"rotation\":{\"x\":0.0,"
            "\"y\":0.0,\"z\":0.0,\"w\":1.0}},"
            "{\"timestamp\":{\"sec\":3,\"nsec\":123},\"parent_frame_id\":\"torso\",\"child_frame_"
            "id\":\"arm \\\"r\\\"\","
            "\"translation\":{\"x\":0.1,\"y\":0.0,\"z\":0.0},\"rotation\":{\"x\":1.0,\"y\":0.0,"
            "\"z\":0.0,\"w\":0.0}}]}");
  const Transform nan[] = {
      {"a", "b", Eigen::Vector3d(std::nan(""), 0, 0), Eigen::Quaterniond::Identity()}};
  EXPECT_FALSE(frame_transforms_json(0, nan));
  EXPECT_FALSE(frame_transforms_json(-1, t));
  EXPECT_NE(frame_transforms_schema().find("\"foxglove.FrameTransforms\""), std::string::npos);
}

TEST(McapRecording, SessionHasTheConventionalChannelsAndAttachments) {
  std::vector<std::uint8_t> bytes;
  {
    auto owned = std::make_unique<MemoryOutput>();
    MemoryOutput* mem = owned.get();
    Recorder rec(std::move(owned), {});
    ASSERT_TRUE(rec.add_device({"imu0", Transport::usb, "xbus", "xsens-dot"}));
    ASSERT_TRUE(rec.attach_configuration("demtrackd.toml", "application/toml", "a = 1\n", 10));
    ASSERT_TRUE(rec.attach_profile("xsens-dot.toml", "application/toml", "codec = \"xbus\"\n", 10));
    ASSERT_TRUE(rec.attach_calibration("t1.toml", "application/toml", "[k]\n", 10));
    Packet p = sample_packet();
    p.device_id = "imu0";
    p.transport = Transport::usb;
    ASSERT_TRUE(rec.record_packet(p, 0));
    Packet q = sample_packet();  // undeclared device: declared on the fly
    ASSERT_TRUE(rec.record_packet(q, 0));
    ImuSample s;
    s.device_id = "imu0";
    s.host_ns = 500;
    s.gyro = Eigen::Vector3d(1, 2, 3);
    ASSERT_TRUE(rec.record_imu(s, 0));
    GloveSample g;
    g.device_id = "glove1";
    g.host_ns = 600;
    ASSERT_TRUE(rec.record_glove(g, 0));
    FrameRecord f{700, {{"wrist", {}, {}, 1}}};
    ASSERT_TRUE(rec.record_frame(f, 0));
    ASSERT_TRUE(rec.record_ground_truth(f, 0));
    const Transform t[] = {
        {"world", "wrist", Eigen::Vector3d(0, 0, 1), Eigen::Quaterniond::Identity()}};
    ASSERT_TRUE(rec.record_transforms(700, t, 0));
    ASSERT_TRUE(rec.record_event(800, EventKind::error, "imu0", "bad_checksum", 0));
    // Rejected, counted, not written.
    FrameRecord bad{900,
                    {{"wrist", {std::numeric_limits<double>::infinity(), 0, 0, 0, 0, 0}, {}, 1}}};
    EXPECT_FALSE(rec.record_frame(bad, 0));
    Packet neg = p;
    neg.t_ns = -1;
    EXPECT_FALSE(rec.record_packet(neg, 0));
    EXPECT_EQ(rec.rejected(), 2U);
    EXPECT_TRUE(rec.recording());
    ASSERT_TRUE(rec.close());
    bytes = mem->bytes();
  }
  const Reader r = Reader::open(bytes);
  ASSERT_TRUE(r.ok()) << r.first_error();
  std::map<std::string, const Channel*> by_topic;
  for (const auto& [id, c] : r.channels()) by_topic[c.topic] = &c;
  for (const char* topic :
       {"/devices/imu0/packets", "/devices/can0:0x123/packets", "/devices/imu0/imu",
        "/devices/glove1/glove", "/frames", "/ground_truth", "/tf", "/events"})
    EXPECT_EQ(by_topic.count(topic), 1U) << topic;
  ASSERT_EQ(by_topic.size(), 8U);
  const Channel& pk = *by_topic["/devices/imu0/packets"];
  EXPECT_EQ(pk.metadata.at("device_id"), "imu0");
  EXPECT_EQ(pk.metadata.at("transport"), "usb");
  EXPECT_EQ(pk.metadata.at("codec"), "xbus");
  EXPECT_EQ(pk.metadata.at("profile"), "xsens-dot");
  EXPECT_EQ(by_topic["/devices/can0:0x123/packets"]->metadata.at("transport"), "can");
  const Schema& tf_schema = r.schemas().at(by_topic["/tf"]->schema_id);
  EXPECT_EQ(tf_schema.name, "foxglove.FrameTransforms");
  EXPECT_EQ(tf_schema.encoding, "jsonschema");
  EXPECT_EQ(by_topic["/tf"]->message_encoding, "json");
  EXPECT_EQ(r.schemas().at(pk.schema_id).name, "demtrack.Packet");

  std::vector<std::string> names;
  for (const auto& a : r.attachments()) names.push_back(a.attachment.name);
  EXPECT_EQ(names, (std::vector<std::string>{"config/demtrackd.toml", "profiles/xsens-dot.toml",
                                             "calibration/t1.toml"}));
  ASSERT_GE(r.metadata().size(), 1U);
  EXPECT_EQ(r.metadata()[0].metadata.name, "demtrack.recording");

  // Messages decode back to what went in.
  std::uint64_t n = 0;
  r.for_each_message(Order::log_time, [&](const MessageRef& m) {
    ++n;
    std::string err;
    if (m.channel->topic == "/devices/imu0/packets") {
      const auto back = decode_packet(m.data, m.channel->metadata.at("device_id"), err);
      EXPECT_TRUE(back) << err;
      if (back) {
        EXPECT_EQ(back->bytes, sample_packet().bytes);
      }
      EXPECT_EQ(m.log_time, static_cast<std::uint64_t>(sample_packet().t_ns));
    } else if (m.channel->topic == "/devices/imu0/imu") {
      const auto back = decode_imu_sample(m.data, "imu0", err);
      EXPECT_TRUE(back && back->gyro && *back->gyro == Eigen::Vector3d(1, 2, 3)) << err;
    } else if (m.channel->topic == "/events") {
      const std::string text(m.data.begin(), m.data.end());
      EXPECT_EQ(
          text,
          "{\"t_ns\":800,\"kind\":\"error\",\"source\":\"imu0\",\"message\":\"bad_checksum\"}");
    }
    return true;
  });
  EXPECT_EQ(n, 8U);
}

TEST(McapRecording, AFullDiskStopsTheRecordingOnly) {
  auto owned = std::make_unique<MemoryOutput>(8192);
  Recorder rec(std::move(owned), {});
  Packet p = sample_packet();
  p.bytes.resize(200);
  std::uint32_t x = 1;
  int accepted = 0;
  for (int i = 0; i < 200; ++i) {
    for (auto& b : p.bytes)
      b = static_cast<std::uint8_t>((x = x * 1664525U + 1013904223U) >> 24);  // incompressible
    p.t_ns = 10'000'000 * i;
    if (rec.record_packet(p, p.t_ns)) ++accepted;
  }
  EXPECT_FALSE(rec.recording());
  EXPECT_EQ(rec.error().sys_errno, ENOSPC);
  EXPECT_GT(rec.dropped(), 0U);
  EXPECT_EQ(accepted + static_cast<int>(rec.dropped()), 200);
  EXPECT_FALSE(rec.record_event(0, EventKind::state, "d", "x", 0));
  EXPECT_FALSE(rec.close());
  auto dead = Recorder::open_file("/dev/full", {});
  EXPECT_FALSE(dead->recording());
  EXPECT_FALSE(dead->record_packet(p, 0));
}

TEST(McapRecording, SameSessionGivesTheSameBytes) {
  auto run = [] {
    auto owned = std::make_unique<MemoryOutput>();
    MemoryOutput* mem = owned.get();
    Recorder rec(std::move(owned), {});
    for (int i = 0; i < 500; ++i) {
      Packet p = sample_packet();
      p.t_ns = i * 1'000'000;
      rec.record_packet(p, p.t_ns);
      const Transform t[] = {
          {"world", "hand", Eigen::Vector3d(0.001 * i, 0, 0), Eigen::Quaterniond::Identity()}};
      rec.record_transforms(p.t_ns, t, p.t_ns);
    }
    rec.close();
    return mem->bytes();
  };
  const auto a = run();
  EXPECT_EQ(a, run());
  EXPECT_GT(a.size(), 1000U);
}

}  // namespace
}  // namespace demtrack::mcap
