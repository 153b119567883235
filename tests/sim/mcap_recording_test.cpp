// The recording layer: message encodings round trip exactly, channels and
// their metadata follow the conventions, Foxglove JSON is well-formed,
// bad values are rejected, and a failed disk stops only the recording.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include <google/protobuf/descriptor.h>
#include <google/protobuf/descriptor.pb.h>

#include "foxglove/FrameTransforms.pb.h"
#include "foxglove/PoseInFrame.pb.h"
#include "foxglove/SceneUpdate.pb.h"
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
  for (const bool v1 : {false, true}) {
    const auto b = v1 ? encode_imu_sample_v1(s) : encode_imu_sample(s);
    const auto back = decode_imu_sample(v1 ? "demtrack.imu_sample.v1" : "protobuf", b, "imu7", err);
    ASSERT_TRUE(back) << err;
    EXPECT_EQ(v1 ? encode_imu_sample_v1(*back) : encode_imu_sample(*back), b);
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
    EXPECT_EQ(*back->counter, 77U);
    EXPECT_EQ(back->host_ns, 42);
    EXPECT_EQ(back->sensor, 3);
  }
  // Every cut of a v1 layout is refused (protobuf has no length to check:
  // a cut at a field boundary is a shorter valid message).
  const auto b = encode_imu_sample_v1(s);
  for (std::size_t n = 0; n < b.size(); ++n)
    EXPECT_FALSE(decode_imu_sample_v1(std::span(b.data(), n), "x", err)) << n;
  EXPECT_FALSE(decode_imu_sample("demtrack.layout", b, "x", err));
  EXPECT_NE(err.find("unknown message encoding"), std::string::npos) << err;
  const std::vector<std::uint8_t> garbage = {0xFF, 0xFF, 0xFF};
  EXPECT_FALSE(decode_imu_sample("protobuf", garbage, "x", err));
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
  for (const bool v1 : {false, true}) {
    const auto gb = v1 ? encode_glove_sample_v1(g) : encode_glove_sample(g);
    const auto gback =
        decode_glove_sample(v1 ? "demtrack.glove_sample.v1" : "protobuf", gb, "glove0", err);
    ASSERT_TRUE(gback) << err;
    EXPECT_EQ(gback->present, g.present);
    EXPECT_EQ(gback->raw, g.raw);
    EXPECT_EQ(gback->normalized, g.normalized);
    EXPECT_EQ(gback->hand, Hand::left);
    EXPECT_FALSE(gback->device_ns.has_value());
    EXPECT_EQ(*gback->counter, 5U);
    EXPECT_EQ(gback->host_ns, 99);
  }

  FrameRecord f;
  f.t_ns = 1'000;
  f.joints.push_back({"wrist", {0.1, 0.2, 0.3, 0.01, 0.02, 0.03}, {1, 2, 3, 4, 5, 6}, 7});
  f.joints.push_back({"index_tip", {}, {}, 0});
  // Exact to the bit, -0.0, subnormals and a pose source the schema does
  // not name included.
  f.joints.push_back({"odd", {-0.0, 5e-324, -1e308, 0, 0, 0}, {0, 0, -0.0, 0, 0, 0}, 0x7F1F});
  const auto pb = encode_frame(f);
  const auto pback = decode_frame("protobuf", pb, err);
  ASSERT_TRUE(pback) << err;
  EXPECT_EQ(*pback, f);
  EXPECT_TRUE(std::signbit(pback->joints[2].pose[0]));
  EXPECT_TRUE(std::signbit(pback->joints[2].velocity[2]));
  const auto fb = encode_frame_v1(f);
  const auto fback = decode_frame("demtrack.frame.v1", fb, err);
  ASSERT_TRUE(fback) << err;
  EXPECT_EQ(*fback, f);
  for (std::size_t n = 0; n < fb.size(); ++n)
    EXPECT_FALSE(decode_frame_v1(std::span(fb.data(), n), err)) << n;
  // A joint count that cannot fit is refused before any allocation.
  auto lie = fb;
  lie[4] = lie[5] = lie[6] = lie[7] = 0xFF;
  EXPECT_FALSE(decode_frame_v1(lie, err));
  EXPECT_NE(err.find("cannot fit"), std::string::npos);
  EXPECT_FALSE(decode_frame("json", pb, err));
}

TEST(McapRecording, EventsDecodeFromProtobufAndFromTheOlderJson) {
  const EventRecord e{800, EventKind::error, "imu0", "bad \"checksum\""};
  std::string err;
  const auto back = decode_event("protobuf", encode_event(e), err);
  ASSERT_TRUE(back) << err;
  EXPECT_EQ(*back, e);
  const std::string json =
      R"({"t_ns":800,"kind":"error","source":"imu0","message":"bad \"checksum\""})";
  const auto old = decode_event(
      "json", std::span(reinterpret_cast<const std::uint8_t*>(json.data()), json.size()), err);
  ASSERT_TRUE(old) << err;
  EXPECT_EQ(*old, e);
  const std::string not_event = R"({"t_ns":"x","kind":"state"})";
  EXPECT_FALSE(decode_event(
      "json", std::span(reinterpret_cast<const std::uint8_t*>(not_event.data()), not_event.size()),
      err));
}

TEST(McapRecording, FoxgloveMessagesParseAsTheirSchemas) {
  const Transform t[] = {
      {"world", "torso", Eigen::Vector3d(0, 0.5, 1.25), Eigen::Quaterniond::Identity()},
      {"torso", "arm", Eigen::Vector3d(0.1, 0, 0), Eigen::Quaterniond(0, 1, 0, 0)}};
  const auto bytes = encode_frame_transforms(3'000'000'123, t);
  ASSERT_TRUE(bytes);
  foxglove::FrameTransforms m;
  ASSERT_TRUE(m.ParseFromArray(bytes->data(), static_cast<int>(bytes->size())));
  ASSERT_EQ(m.transforms_size(), 2);
  EXPECT_EQ(m.transforms(1).timestamp().seconds(), 3);
  EXPECT_EQ(m.transforms(1).timestamp().nanos(), 123);
  EXPECT_EQ(m.transforms(1).parent_frame_id(), "torso");
  EXPECT_EQ(m.transforms(1).child_frame_id(), "arm");
  EXPECT_EQ(m.transforms(1).translation().x(), 0.1);
  EXPECT_EQ(m.transforms(1).rotation().x(), 1.0);
  EXPECT_EQ(m.transforms(0).rotation().w(), 1.0);
  const Transform nan[] = {
      {"a", "b", Eigen::Vector3d(std::nan(""), 0, 0), Eigen::Quaterniond::Identity()}};
  EXPECT_FALSE(encode_frame_transforms(0, nan));
  EXPECT_FALSE(encode_frame_transforms(-1, t));

  const Bone bones[] = {
      {"hips", "spine", Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0, 0, 1.3)},
      {"spine", "head", Eigen::Vector3d(0, 0, 1.3), Eigen::Vector3d(0, 0.1, 1.6)}};
  const auto scene = encode_bones_scene(5'000'000'000, bones);
  ASSERT_TRUE(scene);
  foxglove::SceneUpdate u;
  ASSERT_TRUE(u.ParseFromArray(scene->data(), static_cast<int>(scene->size())));
  ASSERT_EQ(u.entities_size(), 1);
  const auto& e = u.entities(0);
  EXPECT_EQ(e.frame_id(), "world");
  EXPECT_EQ(e.timestamp().seconds(), 5);
  ASSERT_EQ(e.lines_size(), 1);
  EXPECT_EQ(e.lines(0).type(), foxglove::LinePrimitive::LINE_LIST);
  ASSERT_EQ(e.lines(0).points_size(), 3);  // hips, spine, head: each joint once
  EXPECT_EQ(e.lines(0).points(2).y(), 0.1);
  ASSERT_EQ(e.lines(0).indices_size(), 4);  // a pair per bone
  EXPECT_EQ(e.lines(0).indices(0), 0U);
  EXPECT_EQ(e.lines(0).indices(1), 1U);
  EXPECT_EQ(e.lines(0).indices(2), 1U);  // the spine, shared
  EXPECT_EQ(e.lines(0).indices(3), 2U);
  const Bone bad[] = {{"w", "x", Eigen::Vector3d(0, 0, std::nan("")), Eigen::Vector3d::Zero()}};
  EXPECT_FALSE(encode_bones_scene(0, bad));

  const auto pose = encode_pose_in_frame(7'000'000'001, t[1]);
  ASSERT_TRUE(pose);
  foxglove::PoseInFrame p;
  ASSERT_TRUE(p.ParseFromArray(pose->data(), static_cast<int>(pose->size())));
  EXPECT_EQ(p.frame_id(), "torso");
  EXPECT_EQ(p.timestamp().nanos(), 1);
  EXPECT_EQ(p.pose().position().x(), 0.1);
  EXPECT_EQ(p.pose().orientation().x(), 1.0);
  EXPECT_FALSE(encode_pose_in_frame(0, nan[0]));
}

TEST(McapRecording, SchemasAreFileDescriptorSetsWithEveryImport) {
  for (const char* name :
       {"demtrack.msg.ImuSample", "demtrack.msg.GloveSample", "demtrack.msg.Frame",
        "demtrack.msg.Event", "foxglove.FrameTransforms", "foxglove.SceneUpdate"}) {
    const auto data = protobuf_schema(name);
    google::protobuf::FileDescriptorSet set;
    ASSERT_TRUE(set.ParseFromArray(data.data(), static_cast<int>(data.size()))) << name;
    // A fresh pool builds every file from the set alone, imports first.
    google::protobuf::DescriptorPool pool;
    for (const auto& f : set.file()) ASSERT_TRUE(pool.BuildFile(f)) << name << ": " << f.name();
    EXPECT_TRUE(pool.FindMessageTypeByName(name)) << name;
  }
  EXPECT_TRUE(protobuf_schema("demtrack.msg.Nothing").empty());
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
    const Bone b[] = {{"world", "wrist", Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0, 1)}};
    ASSERT_TRUE(rec.record_bones(700, b, 0));
    ASSERT_TRUE(rec.record_root_pose(700, t[0], 0));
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
  for (const char* topic : {"/devices/imu0/packets", "/devices/can0:0x123/packets",
                            "/devices/imu0/imu", "/devices/glove1/glove", "/frames",
                            "/ground_truth", "/tf", "/events", "/agent/bones", "/agent/root_pose"})
    EXPECT_EQ(by_topic.count(topic), 1U) << topic;
  ASSERT_EQ(by_topic.size(), 10U);
  const Channel& pk = *by_topic["/devices/imu0/packets"];
  EXPECT_EQ(pk.metadata.at("device_id"), "imu0");
  EXPECT_EQ(pk.metadata.at("transport"), "usb");
  EXPECT_EQ(pk.metadata.at("codec"), "xbus");
  EXPECT_EQ(pk.metadata.at("profile"), "xsens-dot");
  EXPECT_EQ(by_topic["/devices/can0:0x123/packets"]->metadata.at("transport"), "can");
  const Schema& tf_schema = r.schemas().at(by_topic["/tf"]->schema_id);
  EXPECT_EQ(tf_schema.name, "foxglove.FrameTransforms");
  EXPECT_EQ(tf_schema.encoding, "protobuf");
  EXPECT_EQ(by_topic["/tf"]->message_encoding, "protobuf");
  EXPECT_EQ(r.schemas().at(by_topic["/agent/bones"]->schema_id).name, "foxglove.SceneUpdate");
  for (const char* topic : {"/devices/imu0/imu", "/devices/glove1/glove", "/frames",
                            "/ground_truth", "/events", "/agent/bones", "/agent/root_pose"}) {
    EXPECT_EQ(by_topic[topic]->message_encoding, "protobuf") << topic;
    EXPECT_EQ(r.schemas().at(by_topic[topic]->schema_id).encoding, "protobuf") << topic;
  }
  EXPECT_EQ(r.schemas().at(pk.schema_id).name, "demtrack.Packet");

  std::vector<std::string> names;
  for (const auto& a : r.attachments()) names.push_back(a.attachment.name);
  EXPECT_EQ(names, (std::vector<std::string>{"config/demtrackd.toml", "profiles/xsens-dot.toml",
                                             "calibration/t1.toml"}));
  ASSERT_GE(r.metadata().size(), 2U);
  EXPECT_EQ(r.metadata()[0].metadata.name, "demtrack.recording");
  std::string clock_error;
  const auto clock = read_clock(r, clock_error);
  ASSERT_TRUE(clock) << clock_error;
  // The wall clock of now: some time after 2020, the offset to it fixed.
  EXPECT_GT(clock->realtime_ns, 1'577'836'800'000'000'000);
  const std::int64_t offset = clock->offset_ns();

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
      EXPECT_EQ(m.log_time, static_cast<std::uint64_t>(sample_packet().t_ns + offset));
      EXPECT_EQ(m.publish_time, m.log_time);
    } else if (m.channel->topic == "/devices/imu0/imu") {
      const auto back = decode_imu_sample(m.channel->message_encoding, m.data, "imu0", err);
      EXPECT_TRUE(back && back->gyro && *back->gyro == Eigen::Vector3d(1, 2, 3)) << err;
      EXPECT_EQ(m.log_time, static_cast<std::uint64_t>(500 + offset));
    } else if (m.channel->topic == "/events") {
      const auto e = decode_event(m.channel->message_encoding, m.data, err);
      EXPECT_EQ(e, (EventRecord{800, EventKind::error, "imu0", "bad_checksum"})) << err;
    }
    return true;
  });
  EXPECT_EQ(n, 10U);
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
    p.t_ns = std::int64_t{10'000'000} * i;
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
    Recorder rec(std::move(owned), {}, ClockMapping{5, 1'798'000'000'000'000'000});
    for (int i = 0; i < 500; ++i) {
      Packet p = sample_packet();
      p.t_ns = std::int64_t{i} * 1'000'000;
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
