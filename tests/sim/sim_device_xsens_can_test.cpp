// The simulated MTi-680 on CAN: one frame per output of the profile's
// group, SampleTime first, decoded by the real mti-can decoder into the
// sample sent within the DBC's resolution.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "devices/dbc/dbc_parser.hpp"
#include "devices/profiles/device_profile.hpp"
#include "sim/devices/sim_device_imu.hpp"
#include "sim/devices/sim_device_xsens_can.hpp"
#include "tests/source_root.hpp"

namespace demtrack::sim {
namespace {

const std::string kRoot = demtrack::test::source_root();

struct Collect final : SampleSink {
  std::vector<ImuSample> imu;
  void on_imu(const ImuSample& s) override { imu.push_back(s); }
  void on_glove(const GloveSample&) override {}
};

struct Fixture {
  DeviceProfile profile;
  MtiCanLayout layout;
};

Fixture load() {
  auto p = load_profile(kRoot + "/devices/profiles/xsens-mti680-can.toml");
  EXPECT_TRUE(p.profile);
  auto db = dbc::parse_file(p.profile->mti_can->dbc);
  EXPECT_TRUE(db.database);
  std::string why;
  auto l = MtiCanLayout::bind(std::make_shared<const dbc::Database>(std::move(*db.database)), why);
  EXPECT_TRUE(l) << why;
  return {std::move(*p.profile), std::move(*l)};
}

ImuSample sample(std::uint32_t i, Rng& rng) {
  ImuReading r;
  r.counter = i;
  r.t = 0.01 * i;
  r.device_t = 3.0 + r.t;
  r.gyro = Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal());
  r.accel = Eigen::Vector3d(rng.normal(), rng.normal(), 9.8 + rng.normal());
  r.mag = Eigen::Vector3d(0.4, 0.2, -0.9);
  const Eigen::Quaterniond q(Eigen::AngleAxisd(
      rng.uniform(0, 3), Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal()).normalized()));
  return reading_to_sample(r, PowerUp{}, &q);
}

TEST(SimXsensCanDevice, FramesDecodeToTheSampleSent) {
  Fixture f = load();
  SimXsensCanDevice device(f.layout, f.profile.mti_can->group);
  MtiCanOptions options;
  options.group = f.profile.mti_can->group;
  MtiCanDecoder decoder(f.layout, options);
  SimLink link("can:if=vcan-sim0", Transport::can, PacketKind::can, 0, {}, 3);
  Collect sink;
  Rng rng(6);
  for (std::uint32_t i = 0; i < 200; ++i) {
    const ImuSample s = sample(i, rng);
    std::vector<Packet> frames;
    ImuSample sent;
    ASSERT_EQ(device.emit(s, 0.01 * i, link, frames, &sent), "");
    // One frame per group member, SampleTime (id 0x05) first, each after
    // the previous one's transmission.
    ASSERT_EQ(frames.size(), f.profile.mti_can->group.size());
    EXPECT_EQ(frames.front().can_id, 0x05U);
    for (std::size_t k = 1; k < frames.size(); ++k) {
      EXPECT_GT(frames[k].t_ns - frames[k - 1].t_ns, 0);
      EXPECT_EQ(frames[k].kind, PacketKind::can);
    }
    for (const Packet& p : frames) decoder.decode(p, sink);
    ASSERT_EQ(sink.imu.size(), i + 1);
    const ImuSample& got = sink.imu.back();
    EXPECT_EQ(got.host_ns, frames.front().t_ns);
    ASSERT_TRUE(got.counter && got.device_ns && got.gyro && got.accel && got.orientation);
    EXPECT_EQ(*got.counter, i);
    EXPECT_EQ(*got.device_ns, *sent.device_ns / 1000 * 1000);  // µs
    EXPECT_LE((*got.gyro - *sent.gyro).cwiseAbs().maxCoeff(), std::ldexp(0.5, -9) + 1e-12);
    EXPECT_LE((*got.accel - *sent.accel).cwiseAbs().maxCoeff(), std::ldexp(0.5, -8) + 1e-12);
    EXPECT_LT(got.orientation->angularDistance(*sent.orientation), 4 * std::ldexp(1.0, -15));
    EXPECT_FALSE(got.mag);  // not in the profile's group
    EXPECT_TRUE(got.status.orientation_valid);
  }
  EXPECT_EQ(decoder.errors().total(), 0U) << decoder.errors().last_message();
}

TEST(SimXsensCanDevice, BaseIdShiftsEveryFrame) {
  Fixture f = load();
  SimXsensCanDevice plain(f.layout, f.profile.mti_can->group, 0);
  SimXsensCanDevice shifted(f.layout, f.profile.mti_can->group, 0x40);
  SimLink a("a", Transport::can, PacketKind::can, 0, {}, 1),
      b("b", Transport::can, PacketKind::can, 0, {}, 1);
  Rng rng(2);
  const ImuSample s = sample(1, rng);
  std::vector<Packet> x, y;
  ASSERT_EQ(plain.emit(s, 0, a, x), "");
  ASSERT_EQ(shifted.emit(s, 0, b, y), "");
  ASSERT_EQ(x.size(), y.size());
  for (std::size_t i = 0; i < x.size(); ++i) {
    EXPECT_EQ(y[i].can_id, x[i].can_id + 0x40);
    EXPECT_EQ(y[i].bytes, x[i].bytes);
  }
}

}  // namespace
}  // namespace demtrack::sim
