// The "xbus" Decoder: packets in, ImuSamples out, through the
// reassembler, with device errors and host traffic in the stream.
#include <gtest/gtest.h>

#include "devices/xbus/xbus_config.hpp"
#include "devices/xbus/xbus_decoder.hpp"

namespace demtrack {
namespace {

struct Collect final : SampleSink {
  std::vector<ImuSample> imu;
  void on_imu(const ImuSample& s) override { imu.push_back(s); }
  void on_glove(const GloveSample&) override {}
};

Packet usb(std::vector<std::uint8_t> bytes, std::int64_t t, PacketKind kind = PacketKind::usb_in) {
  Packet p;
  p.device_id = "usb:2639:0017:ABC";
  p.transport = Transport::usb;
  p.kind = kind;
  p.t_ns = t;
  p.endpoint = 0x82;
  p.bytes = std::move(bytes);
  return p;
}

TEST(XbusDecoder, SamplesAcrossSplitTransfers) {
  using namespace xbus;
  DeviceResponder device({{{DataType::packet_counter, Precision::float32, EarthFrame::enu, 0},
                           {DataType::acceleration, Precision::fp1632, EarthFrame::enu, 0}}});
  std::vector<std::uint8_t> stream;
  for (std::uint32_t i = 0; i < 3; ++i) {
    ImuSample s;
    s.counter = i;
    s.accel = Eigen::Vector3d(0, 0, 9.81 + i);
    std::string why;
    const auto m = device.measurement(s, why);
    ASSERT_TRUE(m) << why;
    encode(*m, stream);
  }
  XbusDecoder dec;
  EXPECT_EQ(dec.name(), "xbus");
  Collect sink;
  // Transfers of 7 bytes: every message spans several.
  for (std::size_t off = 0, t = 100; off < stream.size(); off += 7, ++t) {
    const auto end = std::min(stream.size(), off + 7);
    dec.decode(usb({stream.begin() + static_cast<std::ptrdiff_t>(off),
                    stream.begin() + static_cast<std::ptrdiff_t>(end)},
                   static_cast<std::int64_t>(t)),
               sink);
  }
  ASSERT_EQ(sink.imu.size(), 3U);
  for (std::uint32_t i = 0; i < 3; ++i) {
    EXPECT_EQ(sink.imu[i].counter, i);
    EXPECT_NEAR(sink.imu[i].accel->z(), 9.81 + i, 1e-9);
    EXPECT_EQ(sink.imu[i].device_id, "usb:2639:0017:ABC");
  }
  EXPECT_GT(sink.imu[1].host_ns, sink.imu[0].host_ns);
  EXPECT_EQ(dec.errors().total(), 0U);
}

TEST(XbusDecoder, DeviceErrorCountedAndHostTrafficSkipped) {
  using namespace xbus;
  XbusDecoder dec;
  Collect sink;
  dec.decode(usb(encode(Message{0xFF, mid::kGoToConfig, {}}), 1, PacketKind::usb_out), sink);
  EXPECT_EQ(dec.messages(), 0U);
  dec.decode(usb(encode(Message{0xFF, mid::kError, {0x21}}), 2), sink);
  EXPECT_EQ(dec.errors()[DecodeError::device_error], 1U);
  EXPECT_EQ(dec.last_device_error(), 0x21);
  EXPECT_NE(dec.errors().last_message().find("33"), std::string::npos);
  dec.decode(usb(encode(Message{0xFF, mid::kGoToConfigAck, {}}), 3), sink);
  EXPECT_EQ(dec.messages(), 2U);
  EXPECT_TRUE(sink.imu.empty());
}

TEST(XbusDecoder, CorruptMessageGivesNoSampleThenRecovers) {
  using namespace xbus;
  XbusDecoder dec;
  Collect sink;
  auto bad = encode(
      Message{0xFF, mid::kMtData2, {0x80, 0x20, 12, 0x7F, 0xC0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0}});
  dec.decode(usb(bad, 1), sink);
  EXPECT_EQ(dec.errors()[DecodeError::non_finite], 1U);
  EXPECT_TRUE(sink.imu.empty());
  dec.decode(usb(encode(Message{0xFF, mid::kMtData2, {0x10, 0x20, 2, 0, 5}}), 2), sink);
  ASSERT_EQ(sink.imu.size(), 1U);
  EXPECT_EQ(sink.imu[0].counter, 5U);
  EXPECT_FALSE(sink.imu[0].gyro);  // nothing left over from the bad message
}

}  // namespace
}  // namespace demtrack
