// The simulated MTi on USB: its bulk transfers (some messages split in
// two) decode with the real xbus decoder into the samples it was given,
// within float32 precision, with the xsens-mti-usb profile's outputs.
#include <gtest/gtest.h>

#include <filesystem>

#include "devices/profiles/device_profile.hpp"
#include "devices/xbus/xbus_decoder.hpp"
#include "sim/devices/sim_device_imu.hpp"
#include "sim/devices/sim_device_xbus.hpp"
#include "tests/source_root.hpp"

namespace demtrack::sim {
namespace {

const std::string kRoot = demtrack::test::source_root();

struct Collect final : SampleSink {
  std::vector<ImuSample> imu;
  void on_imu(const ImuSample& s) override { imu.push_back(s); }
  void on_glove(const GloveSample&) override {}
};

xbus::OutputConfiguration profile_output() {
  const auto r = load_profile(kRoot + "/devices/profiles/xsens-mti-usb.toml");
  EXPECT_TRUE(r.profile);
  return r.profile->xbus->output;
}

ImuReading reading(std::uint32_t i, Rng& rng) {
  ImuReading r;
  r.counter = 65530 + i;  // the u16 packet counter wraps
  r.t = 0.01 * i + rng.uniform(-5e-5, 5e-5);
  r.device_t = 12.345 + r.t * (1 + 3e-5);
  r.gyro = Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal()) * 2.0;
  r.accel = Eigen::Vector3d(rng.normal(), rng.normal(), 9.8 + rng.normal());
  r.mag = Eigen::Vector3d(rng.normal(0, 2), 19.5 + rng.normal(0, 2), -44 + rng.normal(0, 2));
  r.true_orientation = Eigen::Quaterniond(Eigen::AngleAxisd(
      rng.uniform(0, 3), Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal()).normalized()));
  return r;
}

TEST(SimXbusDevice, TransfersDecodeToTheSamplesSent) {
  const double field = Eigen::Vector3d(0, 19.5, -44).norm();
  SimXbusDevice device(profile_output(), field, 11);
  SimLink link("usb:2639:0003:sn=T", Transport::usb, PacketKind::usb_in, 5'000'000'000, {}, 2);
  XbusDecoder decoder;
  Collect sink;
  Rng rng(4);
  std::vector<Packet> packets;
  std::vector<ImuSample> sent;
  DeviceOrientation orient(8);
  for (std::uint32_t i = 0; i < 300; ++i) {
    const ImuReading r = reading(i, rng);
    const Eigen::Quaterniond q = orient.report(r.true_orientation);
    ImuSample s = reading_to_sample(r, PowerUp{}, &q);
    const std::size_t before = packets.size();
    ImuSample encoded;
    ASSERT_EQ(device.emit(s, r.t, link, packets, &encoded), "");
    ASSERT_GE(packets.size() - before, 1U);
    ASSERT_LE(packets.size() - before, 2U);
    sent.push_back(encoded);
    for (std::size_t k = before; k < packets.size(); ++k) {
      EXPECT_EQ(packets[k].endpoint, 0x81);
      decoder.decode(packets[k], sink);
    }
    // The sample appears with the transfer that completes its message.
    ASSERT_EQ(sink.imu.size(), i + 1);
    EXPECT_EQ(sink.imu.back().host_ns, packets.back().t_ns);
  }
  EXPECT_EQ(decoder.errors().total(), 0U) << decoder.errors().last_message();
  // About a quarter of the messages came in two transfers.
  EXPECT_GT(packets.size(), 300U + 40U);
  EXPECT_LT(packets.size(), 300U + 120U);
  for (std::size_t i = 0; i < sent.size(); ++i) {
    const ImuSample& got = sink.imu[i];
    const ImuSample& want = sent[i];
    ASSERT_TRUE(got.counter && got.device_ns && got.gyro && got.accel && got.mag &&
                got.orientation);
    EXPECT_EQ(*got.counter, *want.counter & 0xFFFFU);
    // SampleTimeFine: whole 100 µs ticks of the device clock.
    EXPECT_EQ(*got.device_ns, *want.device_ns / xbus::kFineTickNs * xbus::kFineTickNs);
    EXPECT_LT((*got.gyro - *want.gyro).norm(), 1e-6 * want.gyro->norm() + 1e-9);
    EXPECT_LT((*got.accel - *want.accel).norm(), 1e-6 * want.accel->norm());
    EXPECT_EQ(got.mag_unit, MagUnit::normalized);
    EXPECT_LT((*got.mag - *want.mag).norm(), 1e-6);
    EXPECT_NEAR(want.mag->norm(), 1.0, 0.15);  // a.u.: about 1 for the earth field
    EXPECT_LT(got.orientation->angularDistance(*want.orientation), 1e-6);
    EXPECT_TRUE(got.status.orientation_valid);
  }
}

TEST(SimXbusDevice, ResetGivesResetAckThenWakeUpAndTheStoredConfigurationAfterIt) {
  SimXbusDevice dev(profile_output(), 50.0, 3);
  SimLink link("u", Transport::usb, PacketKind::usb_in, 0, {}, 3);
  std::vector<xbus::Message> replies;
  dev.responder().on_host_message({xbus::kMasterBusId, xbus::mid::kReset, {}}, replies);
  ASSERT_EQ(replies.size(), 2U);
  EXPECT_EQ(replies[0].mid, xbus::mid::kResetAck);
  EXPECT_EQ(replies[1].mid, xbus::mid::kWakeUp);
  // Restarting: no measurement until the WakeUp window is over.
  Rng rng(3);
  std::vector<Packet> out;
  const ImuSample s = reading_to_sample(reading(0, rng), PowerUp{}, nullptr);
  EXPECT_EQ(dev.emit(s, 0.0, link, out), "device is in config mode");
  EXPECT_TRUE(out.empty());
  dev.responder().wakeup_window_elapsed();  // the host did not answer
  EXPECT_EQ(dev.emit(s, 0.0, link, out), "");
  EXPECT_FALSE(out.empty());
  EXPECT_EQ(dev.responder().configuration(), profile_output());
}

TEST(SimXbusDevice, SameSeedSameBytes) {
  const auto run = [](std::uint64_t seed) {
    SimXbusDevice device(profile_output(), 48, seed);
    SimLink link("u", Transport::usb, PacketKind::usb_in, 0, {}, seed);
    Rng rng(1);
    std::vector<Packet> out;
    for (std::uint32_t i = 0; i < 100; ++i) {
      const ImuReading r = reading(i, rng);
      EXPECT_EQ(device.emit(reading_to_sample(r, {}, nullptr), r.t, link, out), "");
    }
    std::vector<std::pair<std::int64_t, std::vector<std::uint8_t>>> v;
    v.reserve(out.size());
    for (auto& p : out) v.emplace_back(p.t_ns, p.bytes);
    return v;
  };
  EXPECT_EQ(run(3), run(3));
  EXPECT_NE(run(3), run(4));
}

TEST(SimXbusDevice, UnencodableSampleIsRefusedWhole) {
  SimXbusDevice device(profile_output(), 48, 1);
  SimLink link("u", Transport::usb, PacketKind::usb_in, 0, {}, 1);
  ImuSample s;
  s.counter = 1;
  s.device_ns = 0;
  s.gyro = Eigen::Vector3d(std::nan(""), 0, 0);
  s.accel = Eigen::Vector3d(0, 0, 9.8);
  std::vector<Packet> out;
  EXPECT_NE(device.emit(s, 0.0, link, out), "");
  EXPECT_TRUE(out.empty());
}

}  // namespace
}  // namespace demtrack::sim
