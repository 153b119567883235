// The simulated 5DT glove: its reports decode with the real 5dt-ultra
// decoder into the glove model's readings at the protocol's precision.
#include <gtest/gtest.h>

#include <cmath>

#include "devices/glove_5dt/glove_5dt.hpp"
#include "sim/devices/sim_device_5dt.hpp"
#include "sim/motion/motion_library.hpp"

namespace demtrack::sim {
namespace {

struct Collect final : SampleSink {
  std::vector<GloveSample> gloves;
  void on_imu(const ImuSample&) override {}
  void on_glove(const GloveSample& s) override { gloves.push_back(s); }
};

Packet hid(const std::array<std::uint8_t, k5dtReportBytes>& r) {
  Packet p;
  p.device_id = "hid:5d70:0001:sn=T:if0";
  p.kind = PacketKind::hid_input;
  p.bytes.assign(r.begin(), r.end());
  return p;
}

void check_model(const Glove5dtModel& model) {
  GloveErrors errors;
  errors.dropout = 0;
  Sim5dtGlove device(model, errors, 42);
  // The same model and seed give the same readings: the reference.
  GloveModel reference(model.sensors == 5 ? glove_5dt_5_sensors() : glove_5dt_14_sensors(), errors,
                       42);
  Glove5dtDecoder decoder(model);
  Collect sink;
  auto motion = make_session(3, 10.0);
  const auto side = static_cast<std::size_t>(model.hand);
  int reports = 0;
  for (double t = 0; t < 10.0; t += 1.0 / 75) {
    const BodyAngles a = motion->angles(t);
    GloveSample sent;
    const auto report = device.report(a.hands[side], a.arms[side], &sent);
    const auto want = reference.read(a.hands[side], a.arms[side]);
    ASSERT_TRUE(report);
    ASSERT_TRUE(want);
    decoder.decode(hid(*report), sink);
    ASSERT_EQ(sink.gloves.size(), static_cast<std::size_t>(++reports));
    const GloveSample& got = sink.gloves.back();
    EXPECT_EQ(got.hand, model.hand);
    EXPECT_EQ(got.present, sent.present);
    EXPECT_EQ(got.present.count(), model.sensors);
    for (std::size_t i = 0; i < kGloveSensorCount; ++i) {
      if (!got.present.test(i)) continue;
      EXPECT_EQ(got.raw[i], sent.raw[i]);
      // The model's 12-bit count, sent as is and read as count/4096.
      EXPECT_EQ(got.raw[i], std::nearbyint((*want)[i] * 4095.0)) << "sensor " << i;
      EXPECT_EQ(got.normalized[i], got.raw[i] / 4096.0);
      EXPECT_NEAR(got.normalized[i], (*want)[i], 1.0 / 4096) << "sensor " << i;
    }
  }
  EXPECT_EQ(decoder.errors().total(), 0U);
}

TEST(Sim5dtGlove, FourteenSensorRightDecodesToTheModelReadings) {
  check_model({Hand::right, 14, Glove5dtLink::wired});
}

TEST(Sim5dtGlove, FiveSensorLeftDecodesToTheModelReadings) {
  check_model({Hand::left, 5, Glove5dtLink::wired});
}

TEST(Sim5dtGlove, DropsWhatTheModelDrops) {
  GloveErrors errors;
  errors.dropout = 0.5;
  Sim5dtGlove device({Hand::right, 14, Glove5dtLink::wired}, errors, 7);
  const BodyAngles a = neutral_pose();
  int sent = 0;
  for (int i = 0; i < 400; ++i) sent += device.report(a.hands[1], a.arms[1]).has_value();
  EXPECT_GT(sent, 140);
  EXPECT_LT(sent, 260);
}

}  // namespace
}  // namespace demtrack::sim
