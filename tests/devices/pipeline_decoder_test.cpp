// make_decoder and segment_joint: each codec built from its shipped
// profile decodes the bytes of that codec's own encoder; unusable options
// give one line naming the slot.
#include <gtest/gtest.h>

#include "devices/pipeline/pipeline.hpp"
#include "tests/devices/pipeline_test_support.hpp"

namespace demtrack {
namespace {

using namespace pipeline_test;

struct Collect final : SampleSink {
  std::vector<ImuSample> imu;
  std::vector<GloveSample> glove;
  void on_imu(const ImuSample& s) override { imu.push_back(s); }
  void on_glove(const GloveSample& s) override { glove.push_back(s); }
};

TEST(PipelineDecoder, FiveDtFromProfileDecodesItsEncoderBytes) {
  const PipelineDevice d = glove_device("left_glove", /*left=*/true);
  std::string error;
  auto dec = make_decoder(d, error);
  ASSERT_TRUE(dec) << error;
  EXPECT_EQ(dec->name(), "5dt-ultra");
  const GloveSample in = synthetic_glove(Hand::left, 5'000'000, 0.5);
  Collect out;
  dec->decode(glove_packet("hid:1", {Hand::left, 14, Glove5dtLink::wired}, in), out);
  ASSERT_EQ(out.glove.size(), 1U);
  EXPECT_EQ(out.glove[0].hand, Hand::left);
  EXPECT_EQ(out.glove[0].host_ns, 5'000'000);
  for (std::size_t i = 0; i < 14; ++i) {
    EXPECT_TRUE(out.glove[0].present.test(i)) << i;
    EXPECT_EQ(out.glove[0].raw[i], in.raw[i]) << i;
  }
  EXPECT_EQ(dec->errors().total(), 0U);
}

TEST(PipelineDecoder, FiveDtSensorCountComesFromProfile) {
  const PipelineDevice d = glove_device("right_glove", /*left=*/false, 5);
  std::string error;
  auto dec = make_decoder(d, error);
  ASSERT_TRUE(dec) << error;
  Collect out;
  // A 14-sensor report: the 5-sensor decoder reads only slots 0, 3, 6, 9, 12.
  dec->decode(glove_packet("hid:2", {Hand::right, 14, Glove5dtLink::wired},
                           synthetic_glove(Hand::right, 1, 0.3)),
              out);
  ASSERT_EQ(out.glove.size(), 1U);
  EXPECT_EQ(out.glove[0].present.count(), 5U);
  EXPECT_TRUE(out.glove[0].has(GloveSensor::little_near));
  EXPECT_FALSE(out.glove[0].has(GloveSensor::thumb_far));
}

TEST(PipelineDecoder, FiveDtBadOptionsNameTheSlot) {
  PipelineDevice d = glove_device("g", false);
  d.profile.glove_5dt->sensors = 7;
  std::string error;
  EXPECT_FALSE(make_decoder(d, error));
  EXPECT_EQ(error, "slot 'g': 5dt-ultra sensors = 7, expected 5 or 14");
  d.profile.glove_5dt.reset();
  EXPECT_FALSE(make_decoder(d, error));
  EXPECT_EQ(error,
            "slot 'g': codec 5dt-ultra needs the profile's [glove_5dt] options (hand, sensors)");
}

TEST(PipelineDecoder, XbusDecodesProfileOutputConfiguration) {
  const PipelineDevice d = xbus_device("imu", "right_forearm");
  ASSERT_TRUE(d.profile.xbus);
  std::string error;
  auto dec = make_decoder(d, error);
  ASSERT_TRUE(dec) << error;
  EXPECT_EQ(dec->name(), "xbus");
  const ImuSample in = synthetic_imu(1, 30'000'000, 7);
  Collect out;
  dec->decode(xbus_packet("usb:1", in, d.profile.xbus->output), out);
  ASSERT_EQ(out.imu.size(), 1U);
  const ImuSample& s = out.imu[0];
  EXPECT_EQ(s.host_ns, 30'000'000);
  EXPECT_EQ(s.counter, 7U);
  ASSERT_TRUE(s.orientation && s.gyro && s.accel && s.mag);
  EXPECT_LT(s.orientation->angularDistance(*in.orientation), 1e-6);  // float32 on the wire
  EXPECT_LT((*s.gyro - *in.gyro).norm(), 1e-6);
  EXPECT_LT((*s.accel - *in.accel).norm(), 1e-5);
  EXPECT_EQ(dec->errors().total(), 0U);
}

TEST(PipelineDecoder, HidSensorLayoutFromDescriptor) {
  PipelineDevice d;
  d.slot = "hub";
  d.profile = shipped_profile("hid-sensor-imu");
  d.report_descriptor = hid::sensor_hub_descriptor();
  std::string error;
  auto dec = make_decoder(d, error);
  ASSERT_TRUE(dec) << error;
  EXPECT_EQ(dec->name(), "hid-sensor");

  auto layout = hid::HidSensorLayout::from_descriptor(d.report_descriptor);
  ASSERT_TRUE(layout.layout);
  ImuSample in;
  in.accel = Eigen::Vector3d(0.5, -1.0, 9.8);
  in.gyro = Eigen::Vector3d(0.1, 0.2, -0.3);
  Collect out;
  for (auto& bytes : layout.layout->encode(in)) {
    Packet p;
    p.device_id = "hid:hub";
    p.kind = PacketKind::hid_input;
    p.t_ns = 9;
    p.bytes = std::move(bytes);
    dec->decode(p, out);
  }
  EXPECT_EQ(dec->errors().total(), 0U);
  bool saw_accel = false, saw_gyro = false;
  for (const ImuSample& s : out.imu) {
    if (s.accel) saw_accel = (*s.accel - *in.accel).norm() < 0.02;  // 1 mg counts
    if (s.gyro) saw_gyro = (*s.gyro - *in.gyro).norm() < 2e-3;      // 1 mrad/s counts
  }
  EXPECT_TRUE(saw_accel);
  EXPECT_TRUE(saw_gyro);
}

TEST(PipelineDecoder, HidSensorWithoutOrWithBadDescriptor) {
  PipelineDevice d;
  d.slot = "hub";
  d.profile = shipped_profile("hid-sensor-imu");
  std::string error;
  EXPECT_FALSE(make_decoder(d, error));
  EXPECT_EQ(error,
            "slot 'hub': codec hid-sensor needs the device's HID report descriptor, none given");
  d.report_descriptor = {0x05, 0x20, 0x09};  // Usage Page (Sensor), truncated Usage item
  EXPECT_FALSE(make_decoder(d, error));
  EXPECT_EQ(
      error.rfind("slot 'hub': HID report descriptor (3 bytes) unusable: bad_descriptor: ", 0), 0U)
      << error;
}

TEST(PipelineDecoder, MtiCanLoadsTheProfilesDbcAndGroup) {
  PipelineDevice d;
  d.slot = "can_imu";
  d.profile = shipped_profile("xsens-mti680-can");
  ASSERT_TRUE(d.profile.mti_can);
  std::string error;
  auto dec = make_decoder(d, error);
  ASSERT_TRUE(dec) << error;
  EXPECT_EQ(dec->name(), "mti-can");

  MtiCanEncoder enc(shipped_mti_layout(), d.profile.mti_can->group);
  ImuSample in = synthetic_imu(0, 2'000'000'000, 11);
  in.device_ns = 2'000'000'000;
  in.device_id = "can:can0";
  std::vector<Packet> frames;
  ASSERT_EQ(enc.encode(in, frames), "");
  Collect out;
  for (const Packet& p : frames) dec->decode(p, out);
  // The profile's group is complete after the last frame: emitted at once.
  ASSERT_EQ(out.imu.size(), 1U);
  EXPECT_EQ(out.imu[0].sensor, 0);
  ASSERT_TRUE(out.imu[0].orientation && out.imu[0].gyro && out.imu[0].accel);
  EXPECT_LT(out.imu[0].orientation->angularDistance(*in.orientation), 1e-3);
  EXPECT_EQ(dec->errors().total(), 0U);
}

TEST(PipelineDecoder, MtiCanMissingDbcNamesSlotAndFile) {
  PipelineDevice d;
  d.slot = "can_imu";
  d.profile = shipped_profile("xsens-mti680-can");
  d.profile.mti_can->dbc = "/nonexistent/x.dbc";
  std::string error;
  EXPECT_FALSE(make_decoder(d, error));
  EXPECT_EQ(error.rfind("slot 'can_imu': DBC /nonexistent/x.dbc", 0), 0U) << error;
  d.profile.mti_can.reset();
  EXPECT_FALSE(make_decoder(d, error));
  EXPECT_EQ(error, "slot 'can_imu': codec mti-can needs the profile's [mti_can] dbc file");
}

TEST(PipelineDecoder, UnknownCodec) {
  PipelineDevice d = xbus_device("x", "chest");
  d.profile.codec = "vrpn";
  std::string error;
  EXPECT_FALSE(make_decoder(d, error));
  EXPECT_EQ(error, "slot 'x': unknown codec 'vrpn' (known: 5dt-ultra, hid-sensor, xbus, mti-can)");
}

TEST(PipelineDecoder, EveryKnownCodecHasAFactory) {
  for (const std::string_view codec : known_codecs()) {
    PipelineDevice d;
    d.slot = "s";
    d.profile.codec = std::string(codec);
    std::string error;
    make_decoder(d, error);  // may fail for missing options, never as unknown
    EXPECT_EQ(error.find("unknown codec"), std::string::npos) << codec << ": " << error;
  }
}

TEST(SegmentJoint, EveryProfileSegment) {
  using skel::BodyJoint;
  using skel::HandJoint;
  using skel::Side;
  EXPECT_EQ(segment_joint("pelvis"), skel::joint(BodyJoint::hips));
  EXPECT_EQ(segment_joint("spine"), skel::joint(BodyJoint::spine));
  EXPECT_EQ(segment_joint("chest"), skel::joint(BodyJoint::chest));
  EXPECT_EQ(segment_joint("head"), std::nullopt);
  EXPECT_EQ(segment_joint("left_shoulder"), skel::joint(BodyJoint::left_shoulder));
  EXPECT_EQ(segment_joint("left_upper_arm"), skel::joint(BodyJoint::left_upper_arm));
  EXPECT_EQ(segment_joint("left_forearm"), skel::joint(BodyJoint::left_forearm));
  EXPECT_EQ(segment_joint("left_hand"), skel::joint(Side::left, HandJoint::wrist));
  EXPECT_EQ(segment_joint("right_shoulder"), skel::joint(BodyJoint::right_shoulder));
  EXPECT_EQ(segment_joint("right_upper_arm"), skel::joint(BodyJoint::right_upper_arm));
  EXPECT_EQ(segment_joint("right_forearm"), skel::joint(BodyJoint::right_forearm));
  EXPECT_EQ(segment_joint("right_hand"), skel::joint(Side::right, HandJoint::wrist));
  EXPECT_EQ(segment_joint("tail"), std::nullopt);
  // Every segment but the head maps onto a joint of the same name (hands: the wrist).
  for (const std::string_view s : body_segments()) {
    const auto j = segment_joint(s);
    if (s == "head") continue;
    ASSERT_TRUE(j) << s;
    const std::string name(skel::joint_name(*j));
    if (s == "pelvis") {
      EXPECT_EQ(name, "hips");
    } else if (s.ends_with("_hand")) {
      EXPECT_EQ(name, std::string(s.substr(0, s.find('_'))) + "_wrist");
    } else {
      EXPECT_EQ(name, s);
    }
  }
}

}  // namespace
}  // namespace demtrack
