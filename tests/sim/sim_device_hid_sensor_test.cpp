// The simulated HID Sensor hub IMU: its input reports decode with the
// real hid-sensor decoder (layout from the device's own descriptor) into
// the sample sent, within the descriptor's resolutions.
#include <gtest/gtest.h>

#include "sim/devices/sim_device_hid_sensor.hpp"
#include "sim/devices/sim_device_imu.hpp"

namespace demtrack::sim {
namespace {

struct Collect final : SampleSink {
  std::vector<ImuSample> imu;
  void on_imu(const ImuSample& s) override { imu.push_back(s); }
  void on_glove(const GloveSample&) override {}
};

ImuSample sample(std::uint32_t i, double device_t, Rng& rng) {
  ImuReading r;
  r.counter = i;
  r.t = 0.01 * i;
  r.device_t = device_t;
  r.gyro = Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal());
  r.accel = Eigen::Vector3d(rng.normal(), rng.normal(), 9.8 + rng.normal());
  r.mag = Eigen::Vector3d(rng.normal(0, 20), 19.5, -44);
  const Eigen::Quaterniond q(Eigen::AngleAxisd(
      rng.uniform(0, 3), Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal()).normalized()));
  return reading_to_sample(r, PowerUp{}, &q);
}

TEST(SimHidSensorDevice, ReportsDecodeToTheSampleSent) {
  SimHidSensorDevice device;
  auto layout = hid::HidSensorLayout::from_descriptor(device.report_descriptor());
  ASSERT_TRUE(layout.layout) << layout.error.message;
  hid::HidSensorDecoder decoder(std::move(*layout.layout));
  SimLink link("hid:1209:0001:sn=T:if0", Transport::hid, PacketKind::hid_input, 0, {}, 3);
  Collect sink;
  Rng rng(5);
  for (std::uint32_t i = 0; i < 200; ++i) {
    const ImuSample s = sample(i, 7.0 + 0.01 * i, rng);
    std::vector<Packet> reports;
    ASSERT_EQ(device.emit(s, 0.01 * i, link, reports), "");
    ASSERT_EQ(reports.size(), 4U);  // accelerometer, gyrometer, compass, orientation
    const std::size_t before = sink.imu.size();
    for (const Packet& p : reports) decoder.decode(p, sink);
    ASSERT_EQ(sink.imu.size(), before + 4);
    bool accel = false, gyro = false, mag = false, quat = false;
    for (std::size_t k = before; k < sink.imu.size(); ++k) {
      const ImuSample& got = sink.imu[k];
      EXPECT_EQ(got.host_ns, reports[k - before].t_ns);
      if (got.accel) {
        accel = true;
        EXPECT_LE((*got.accel - *s.accel).cwiseAbs().maxCoeff(), 0.5e-3 * 9.80665 + 1e-9);
        ASSERT_TRUE(got.device_ns);
        EXPECT_NEAR(static_cast<double>(*got.device_ns), static_cast<double>(*s.device_ns), 0.5e6);
      }
      if (got.gyro) {
        gyro = true;
        EXPECT_LE((*got.gyro - *s.gyro).cwiseAbs().maxCoeff(), 0.5e-3 + 1e-9);
        ASSERT_TRUE(got.device_ns);
        EXPECT_NEAR(static_cast<double>(*got.device_ns), static_cast<double>(*s.device_ns), 0.5e3);
      }
      if (got.mag) {
        mag = true;
        EXPECT_LE((*got.mag - *s.mag).cwiseAbs().maxCoeff(), 0.05 + 1e-9);
      }
      if (got.orientation) {
        quat = true;
        EXPECT_LT(got.orientation->angularDistance(*s.orientation), 4e-4);
      }
    }
    EXPECT_TRUE(accel && gyro && mag && quat);
  }
  EXPECT_EQ(decoder.errors().total(), 0U) << decoder.errors().last_message();
}

TEST(SimHidSensorDevice, TimestampsWrapAtTheirFieldWidth) {
  SimHidSensorDevice device;
  auto layout = hid::HidSensorLayout::from_descriptor(device.report_descriptor());
  ASSERT_TRUE(layout.layout);
  hid::HidSensorDecoder decoder(std::move(*layout.layout));
  SimLink link("h", Transport::hid, PacketKind::hid_input, 0, {}, 3);
  Collect sink;
  Rng rng(1);
  // 5000 s on the device clock: past the 2^32 µs (≈ 4295 s) of the
  // gyrometer's timestamp, well within the accelerometer's 2^32 ms.
  const ImuSample s = sample(0, 5000.0, rng);
  std::vector<Packet> reports;
  ASSERT_EQ(device.emit(s, 0.0, link, reports), "");
  for (const Packet& p : reports) decoder.decode(p, sink);
  bool seen = false;
  for (const ImuSample& got : sink.imu) {
    if (got.gyro) {
      seen = true;
      EXPECT_EQ(*got.device_ns, (5'000'000'000LL - 4'294'967'296LL) * 1000);
    } else if (got.accel) {
      EXPECT_EQ(*got.device_ns, 5'000'000'000'000LL);
    }
  }
  EXPECT_TRUE(seen);
}

}  // namespace
}  // namespace demtrack::sim
