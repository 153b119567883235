// Pipeline::create: configuration errors (exact messages) and the fuser
// bindings derived from the profiles.
#include <gtest/gtest.h>

#include "devices/pipeline/pipeline.hpp"
#include "tests/devices/pipeline_test_support.hpp"

namespace demtrack {
namespace {

using namespace pipeline_test;

PipelineConfig station() {
  PipelineConfig c;
  c.devices.push_back(xbus_device("l_fore", "left_forearm"));
  c.devices.push_back(xbus_device("r_fore", "right_forearm"));
  c.devices.push_back(glove_device("l_glove", true));
  c.devices.push_back(glove_device("r_glove", false));
  return c;
}

std::string create_error(PipelineConfig c) {
  std::string error;
  auto p = Pipeline::create(std::move(c), error);
  EXPECT_FALSE(p);
  return error;
}

TEST(PipelineConfig, ValidStationBuildsBindingsKeyedBySlot) {
  std::string error;
  auto p = Pipeline::create(station(), error);
  ASSERT_TRUE(p) << error;
  const fusion::FuserConfig& fc = p->fuser().config();
  ASSERT_EQ(fc.imus.size(), 2U);
  EXPECT_EQ(fc.imus[0].device_id, "l_fore");
  EXPECT_EQ(fc.imus[0].segment, skel::joint(skel::BodyJoint::left_forearm));
  EXPECT_EQ(fc.imus[1].device_id, "r_fore");
  EXPECT_EQ(fc.imus[1].segment, skel::joint(skel::BodyJoint::right_forearm));
  ASSERT_EQ(fc.gloves.size(), 2U);
  EXPECT_EQ(fc.gloves[0].device_id, "l_glove");
  EXPECT_EQ(fc.gloves[0].side, skel::Side::left);
  EXPECT_EQ(fc.gloves[1].device_id, "r_glove");
  EXPECT_EQ(fc.gloves[1].side, skel::Side::right);
  ASSERT_EQ(p->devices().size(), 4U);
  EXPECT_EQ(p->devices()[2].slot, "l_glove");
  EXPECT_EQ(p->devices()[2].codec, "5dt-ultra");
  EXPECT_FALSE(p->devices()[2].attached);
}

TEST(PipelineConfig, NominalMountingMapsSensorVectorsIntoTheSegment) {
  PipelineConfig c;
  PipelineDevice d;
  d.slot = "can";
  d.profile = shipped_profile("xsens-mti680-can");  // axes "x=-x, y=-y, z=z"
  c.devices.push_back(d);
  PipelineDevice h;
  h.slot = "hub";
  h.profile = shipped_profile("hid-sensor-imu");  // axes "x=y, y=-x, z=z"
  c.devices.push_back(h);
  std::string error;
  auto p = Pipeline::create(c, error);
  ASSERT_TRUE(p) << error;
  const auto& imus = p->fuser().config().imus;
  ASSERT_EQ(imus.size(), 2U);
  // v_segment = q * v_sensor: sensor +x (the MTi's connector side) is segment −x.
  EXPECT_LT(
      (imus[0].nominal_sensor_to_segment * Eigen::Vector3d::UnitX() + Eigen::Vector3d::UnitX())
          .norm(),
      1e-15);
  // "x=y": segment x is sensor y, so sensor +y lands on segment +x, sensor +x on segment −y.
  EXPECT_LT(
      (imus[1].nominal_sensor_to_segment * Eigen::Vector3d::UnitY() - Eigen::Vector3d::UnitX())
          .norm(),
      1e-15);
  EXPECT_LT(
      (imus[1].nominal_sensor_to_segment * Eigen::Vector3d::UnitX() + Eigen::Vector3d::UnitY())
          .norm(),
      1e-15);
}

TEST(PipelineConfig, EmptySlot) {
  PipelineConfig c = station();
  c.devices[1].slot = "";
  EXPECT_EQ(create_error(c), "device 1 (profile 'xsens-mti-usb'): empty slot name");
}

TEST(PipelineConfig, DuplicateSlot) {
  PipelineConfig c = station();
  c.devices[3].slot = "l_glove";
  EXPECT_EQ(create_error(c), "slot 'l_glove': configured twice; slot names must be unique");
}

TEST(PipelineConfig, UnknownCodec) {
  PipelineConfig c = station();
  c.devices[0].profile.codec = "xbus2";
  EXPECT_EQ(create_error(c),
            "slot 'l_fore': unknown codec 'xbus2' (known: 5dt-ultra, hid-sensor, xbus, mti-can)");
}

TEST(PipelineConfig, HeadImuHasNoJoint) {
  PipelineConfig c = station();
  c.devices[1].profile.imus[0].segment = "head";
  EXPECT_EQ(create_error(c),
            "slot 'r_fore': imu sensor 0 on segment 'head', which the skeleton has no joint for");
}

TEST(PipelineConfig, UnknownSegment) {
  PipelineConfig c = station();
  c.devices[1].profile.imus[0].segment = "right_foot";
  EXPECT_EQ(create_error(c), "slot 'r_fore': imu sensor 0 on unknown segment 'right_foot'");
}

TEST(PipelineConfig, TwoImusOnOneSegment) {
  PipelineConfig c = station();
  c.devices[1].profile.imus[0].segment = "left_forearm";
  EXPECT_EQ(create_error(c),
            "slot 'r_fore': imu sensor 0 on segment 'left_forearm', already driven by slot "
            "'l_fore' imu sensor 0");
}

TEST(PipelineConfig, SameSensorTwiceInOneProfile) {
  PipelineConfig c = station();
  ImuChannel again = c.devices[0].profile.imus[0];
  again.segment = "left_upper_arm";
  c.devices[0].profile.imus.push_back(again);
  EXPECT_EQ(create_error(c), "slot 'l_fore': imu sensor 0 is listed twice");
}

TEST(PipelineConfig, TwoGlovesForOneHand) {
  PipelineConfig c = station();
  c.devices[3] = glove_device("r_glove", /*left=*/true, 5);
  EXPECT_EQ(create_error(c),
            "slot 'r_glove': a glove for the left hand is already configured in slot 'l_glove'");
}

TEST(PipelineConfig, GloveCodecWithoutOptions) {
  PipelineConfig c = station();
  c.devices[2].profile.glove_5dt.reset();
  EXPECT_EQ(create_error(c),
            "slot 'l_glove': codec 5dt-ultra needs the profile's [glove_5dt] options (hand, "
            "sensors)");
}

TEST(PipelineConfig, DecoderOptionsAreCheckedAtCreate) {
  PipelineConfig c = station();
  PipelineDevice d;
  d.slot = "can";
  d.profile = shipped_profile("xsens-mti680-can");
  d.profile.mti_can->dbc = "/nonexistent/mti.dbc";
  c.devices.push_back(d);
  EXPECT_EQ(create_error(c).rfind("slot 'can': DBC /nonexistent/mti.dbc", 0), 0U);
}

TEST(PipelineConfig, HidSensorDescriptorMayComeAtAttach) {
  PipelineConfig c;
  PipelineDevice h;
  h.slot = "hub";
  h.profile = shipped_profile("hid-sensor-imu");
  c.devices.push_back(h);
  std::string error;
  auto p = Pipeline::create(c, error);
  ASSERT_TRUE(p) << error;
  EXPECT_EQ(p->attach("hub", "hid:1"),
            "slot 'hub': codec hid-sensor needs the device's HID report descriptor, none given");
  EXPECT_EQ(p->attach("hub", "hid:1", hid::sensor_hub_descriptor()), std::nullopt);
  EXPECT_TRUE(p->devices()[0].attached);
  EXPECT_FALSE(p->config().devices[0].report_descriptor.empty());
}

TEST(PipelineConfig, OutputPeriodRange) {
  PipelineConfig c = station();
  c.output_period_ns = 999'999;
  EXPECT_EQ(create_error(c),
            "output_period_ns 999999 is outside 1000000 .. 1000000000 (1 ms .. 1 s)");
  c.output_period_ns = 1'000'000'001;
  EXPECT_EQ(create_error(c),
            "output_period_ns 1000000001 is outside 1000000 .. 1000000000 (1 ms .. 1 s)");
  for (const std::int64_t ok : {1'000'000LL, 1'000'000'000LL}) {
    c.output_period_ns = ok;
    std::string error;
    EXPECT_TRUE(Pipeline::create(c, error)) << error;
  }
}

TEST(PipelineConfig, BodyMeasurements) {
  PipelineConfig c = station();
  c.body.height = -1;
  const auto why = skel::validate(c.body);
  ASSERT_TRUE(why);
  EXPECT_EQ(create_error(c), "body measurements: " + *why);
}

TEST(PipelineConfig, BodyCalibrationMustMatchTheImus) {
  PipelineConfig c = station();
  c.body_calibration = fusion::BodyCalibration{};
  c.body_calibration->imus.resize(3);
  EXPECT_EQ(create_error(c),
            "body_calibration has 3 imus, expected 2 (one per IMU channel of the devices, in "
            "order)");
  c.body_calibration->imus.resize(2);
  c.body_calibration->imus[1].heading = std::nan("");
  EXPECT_EQ(create_error(c),
            "body_calibration imu 1 (slot 'r_fore' imu sensor 0): expected a finite heading and "
            "a unit segment_to_sensor quaternion");
}

TEST(PipelineConfig, BodyCalibrationIsApplied) {
  PipelineConfig c = station();
  fusion::BodyCalibration cal;
  cal.imus.resize(2);
  cal.imus[1].calibrated = true;
  cal.imus[1].heading = 0.25;
  cal.imus[1].segment_to_sensor =
      Eigen::Quaterniond(Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitY()));
  c.body_calibration = cal;
  std::string error;
  auto p = Pipeline::create(c, error);
  ASSERT_TRUE(p) << error;
  const auto& got = p->fuser().body_calibration();
  ASSERT_EQ(got.imus.size(), 2U);
  EXPECT_FALSE(got.imus[0].calibrated);
  EXPECT_TRUE(got.imus[1].calibrated);
  EXPECT_EQ(got.imus[1].heading, 0.25);
}

}  // namespace
}  // namespace demtrack
