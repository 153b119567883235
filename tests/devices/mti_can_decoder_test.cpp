// mti-can: the shipped MTi-680 DBC, golden frames worked out from the
// public scalings, grouping into samples, round trips and errors.
#include <gtest/gtest.h>

#include <filesystem>

#include "devices/dbc/dbc_parser.hpp"
#include "devices/dbc/mti_can_decoder.hpp"
#include "tests/source_root.hpp"

namespace demtrack {
namespace {

using Bytes = std::vector<std::uint8_t>;

const std::string kRoot = demtrack::test::source_root();

struct Collect final : SampleSink {
  std::vector<ImuSample> imu;
  void on_imu(const ImuSample& s) override { imu.push_back(s); }
  void on_glove(const GloveSample&) override {}
};

MtiCanLayout layout() {
  auto r = dbc::parse_file(kRoot + "/devices/dbc/xsens_mti680.dbc");
  EXPECT_TRUE(r.database) << r.error->to_string();
  std::string why;
  auto l = MtiCanLayout::bind(std::make_shared<const dbc::Database>(std::move(*r.database)), why);
  EXPECT_TRUE(l) << why;
  return std::move(*l);
}

Packet frame(std::uint32_t id, Bytes data, std::int64_t t = 0) {
  Packet p;
  p.device_id = "can:can0:mti";
  p.transport = Transport::can;
  p.kind = PacketKind::can;
  p.can_id = id;
  p.t_ns = t;
  p.bytes = std::move(data);
  return p;
}

TEST(MtiCan, GoldenFramesIntoOneSample) {
  MtiCanDecoder dec(layout());
  EXPECT_EQ(dec.name(), "mti-can");
  Collect sink;
  dec.decode(frame(0x05, {0x00, 0x00, 0x27, 0x10}, 100), sink);  // 10000 µs
  dec.decode(frame(0x06, {0x01, 0x02}, 101), sink);              // counter 258
  dec.decode(frame(0x11, {0x00, 0x00, 0x02, 0x02}, 102), sink);  // bits 1 and 9
  dec.decode(frame(0x21, {0x7F, 0xFF, 0, 0, 0, 0, 0, 0}, 103), sink);
  dec.decode(frame(0x32, {0x02, 0x00, 0xFE, 0x00, 0x00, 0x80}, 104), sink);  // 1, -1, 0.25 rad/s
  dec.decode(frame(0x34, {0x09, 0xCF, 0x00, 0x00, 0xFF, 0x00}, 105), sink);  // 2511/256, 0, -1
  dec.decode(frame(0x41, {0x04, 0x00, 0, 0, 0, 0}, 106), sink);              // 1 a.u.
  dec.decode(frame(0x31, {0x40, 0x00, 0, 0, 0xC0, 0x00, 0x10}, 107), sink);  // 16384·2^-16
  EXPECT_TRUE(sink.imu.empty());  // the group is open until the next one starts
  dec.decode(frame(0x05, {0x00, 0x00, 0x4E, 0x20}, 200), sink);
  ASSERT_EQ(sink.imu.size(), 1U);
  const ImuSample& s = sink.imu[0];
  EXPECT_EQ(s.device_id, "can:can0:mti");
  EXPECT_EQ(s.host_ns, 100);
  EXPECT_EQ(s.device_ns, 10'000'000);
  EXPECT_EQ(s.counter, 258U);
  EXPECT_TRUE(s.status.orientation_valid);
  EXPECT_TRUE(s.status.clipping_acc);
  EXPECT_EQ(s.status.raw, 0x202U);
  EXPECT_EQ(s.orientation->w(), 1.0);  // normalised
  EXPECT_EQ(*s.gyro, Eigen::Vector3d(1.0, -1.0, 0.25));
  EXPECT_EQ(*s.accel, Eigen::Vector3d(2511.0 / 256.0, 0.0, -1.0));
  EXPECT_EQ(*s.mag, Eigen::Vector3d(1.0, 0.0, 0.0));
  EXPECT_EQ(s.mag_unit, MagUnit::normalized);
  EXPECT_EQ(*s.delta_v, Eigen::Vector3d(0.25, 0.0, -0.25));
  EXPECT_EQ(dec.errors().total(), 0U);
  dec.flush(sink);
  ASSERT_EQ(sink.imu.size(), 2U);
  EXPECT_EQ(sink.imu[1].device_ns, 20'000'000);
}

TEST(MtiCan, CompleteGroupIsEmittedAtOnce) {
  MtiCanDecoder dec(layout(),
                    MtiCanOptions{{MtiCanMessage::sample_time, MtiCanMessage::rate_of_turn}, 2});
  Collect sink;
  dec.decode(frame(0x05, {0, 0, 0, 1}), sink);
  EXPECT_TRUE(sink.imu.empty());
  dec.decode(frame(0x32, {0, 0, 0, 0, 0, 0}), sink);
  ASSERT_EQ(sink.imu.size(), 1U);
  EXPECT_EQ(sink.imu[0].sensor, 2);
  dec.flush(sink);
  EXPECT_EQ(sink.imu.size(), 1U);  // nothing pending
}

TEST(MtiCan, RepeatedKindWithoutSampleTimeStartsNewGroup) {
  MtiCanDecoder dec(layout());
  Collect sink;
  dec.decode(frame(0x32, {0x02, 0, 0, 0, 0, 0}, 1), sink);
  dec.decode(frame(0x34, {0, 0, 0, 0, 0x02, 0}, 2), sink);
  dec.decode(frame(0x32, {0x04, 0, 0, 0, 0, 0}, 3), sink);
  ASSERT_EQ(sink.imu.size(), 1U);
  EXPECT_EQ(sink.imu[0].gyro->x(), 1.0);
  EXPECT_FALSE(sink.imu[0].device_ns);
  EXPECT_TRUE(sink.imu[0].accel);
  // A repeated SampleTime with the same value stays in its group.
  dec.decode(frame(0x05, {0, 0, 0, 9}, 4), sink);
  dec.decode(frame(0x05, {0, 0, 0, 9}, 5), sink);
  EXPECT_EQ(sink.imu.size(), 2U);
  dec.flush(sink);
  EXPECT_EQ(sink.imu.size(), 3U);
}

TEST(MtiCan, EncoderRoundTrip) {
  MtiCanEncoder enc(layout());
  ImuSample in;
  in.device_id = "sim:mti";
  in.host_ns = 77;
  in.device_ns = 123'456'000;
  in.counter = 70000;  // wraps to 16 bits on the wire
  in.status.raw = 0x3;
  in.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(1.0, Eigen::Vector3d(0, 0.6, 0.8)));
  in.delta_q = Eigen::Quaterniond::Identity();
  in.gyro = Eigen::Vector3d(0.5, -2.0, 10.0);
  in.accel = Eigen::Vector3d(0.0, 0.1, 9.81);
  in.free_accel = Eigen::Vector3d(0.01, -0.02, 0.03);
  in.mag = Eigen::Vector3d(0.2, -0.3, 0.9);
  in.delta_v = Eigen::Vector3d(0.0981, 0.0, -0.001);
  std::vector<Packet> frames;
  ASSERT_EQ(enc.encode(in, frames), "");
  ASSERT_EQ(frames.size(), 10U);
  EXPECT_EQ(frames[0].can_id, 0x05U);                           // SampleTime first
  EXPECT_EQ(frames[0].bytes, (Bytes{0x00, 0x01, 0xE2, 0x40}));  // 123456 µs
  MtiCanDecoder dec(layout());
  Collect sink;
  for (const auto& f : frames) dec.decode(f, sink);
  dec.flush(sink);
  ASSERT_EQ(sink.imu.size(), 1U) << dec.errors().last_message();
  const ImuSample& out = sink.imu[0];
  EXPECT_EQ(out.device_ns, in.device_ns);
  EXPECT_EQ(out.counter, 70000U & 0xFFFFU);
  EXPECT_EQ(out.status.raw, 0x3U);
  EXPECT_LT(out.orientation->angularDistance(*in.orientation), 1e-4);
  EXPECT_LT(out.delta_q->angularDistance(*in.delta_q), 1e-4);
  EXPECT_LT((*out.gyro - *in.gyro).cwiseAbs().maxCoeff(), 0.5 / 512);
  EXPECT_LT((*out.accel - *in.accel).cwiseAbs().maxCoeff(), 0.5 / 256);
  EXPECT_LT((*out.free_accel - *in.free_accel).cwiseAbs().maxCoeff(), 0.5 / 256);
  EXPECT_LT((*out.mag - *in.mag).cwiseAbs().maxCoeff(), 0.5 / 1024);
  // The exponent keeps the largest component near full int16 scale.
  EXPECT_LT((*out.delta_v - *in.delta_v).cwiseAbs().maxCoeff(), 0.0981 / 32767);
  EXPECT_EQ(dec.errors().total(), 0U);
}

TEST(MtiCan, EncoderRejectsOutOfRange) {
  MtiCanEncoder enc(layout(), {MtiCanMessage::sample_time, MtiCanMessage::rate_of_turn});
  ImuSample in;
  in.device_ns = 1000;
  in.gyro = Eigen::Vector3d(100.0, 0, 0);  // > 64 rad/s
  std::vector<Packet> frames;
  const std::string why = enc.encode(in, frames);
  EXPECT_NE(why.find("GyrX"), std::string::npos) << why;
  EXPECT_TRUE(frames.empty());
}

TEST(MtiCan, ErrorsAreCountedAndGiveNoData) {
  MtiCanDecoder dec(layout());
  Collect sink;
  dec.decode(frame(0x01, {0x01}), sink);
  EXPECT_EQ(dec.errors()[DecodeError::device_error], 1U);
  EXPECT_EQ(dec.last_device_error(), 1);
  EXPECT_NE(dec.errors().last_message().find("output buffer overflow"), std::string::npos);
  dec.decode(frame(0x32, {0, 0, 0, 0, 0}), sink);  // DLC 5, needs 6
  EXPECT_EQ(dec.errors()[DecodeError::bad_length], 1U);
  dec.decode(frame(0x21, {0x10, 0, 0, 0, 0, 0, 0, 0}), sink);  // norm 0.125
  EXPECT_EQ(dec.errors()[DecodeError::out_of_range], 1U);
  dec.decode(frame(0x7FF, {0}), sink);
  EXPECT_EQ(dec.errors()[DecodeError::unknown_id], 1U);
  dec.decode(frame(0x22, {0, 0, 0, 0, 0, 0}), sink);  // Euler: in the DBC, not mapped
  EXPECT_EQ(dec.ignored(), 1U);
  dec.decode(frame(0x02, {0x05}), sink);
  EXPECT_EQ(dec.warnings(), 1U);
  Packet err = frame(0x20000004U, {0, 0, 0, 0, 0, 0, 0, 0});
  err.kind = PacketKind::can_error;
  dec.decode(err, sink);
  EXPECT_EQ(dec.errors()[DecodeError::unsupported], 1U);
  dec.flush(sink);
  EXPECT_TRUE(sink.imu.empty());
}

TEST(MtiCan, LayoutRejectsDbcWithWrongSignals) {
  auto r = dbc::parse("BO_ 50 RateOfTurn: 6 MTi\n SG_ X : 7|16@0- (1,0) [0|0] \"\" H\n");
  ASSERT_TRUE(r.database);
  std::string why;
  EXPECT_FALSE(
      MtiCanLayout::bind(std::make_shared<const dbc::Database>(std::move(*r.database)), why));
  EXPECT_NE(why.find("'RateOfTurn' has 1 signals, mti-can expects 3"), std::string::npos) << why;
}

}  // namespace
}  // namespace demtrack
