#include "devices/hid/hid_sensor.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "devices/hid/hid_descriptor_builder.hpp"
#include "devices/hid/hid_sensor_hub.hpp"
#include "devices/hid/hid_sensor_usages.hpp"
#include "hid_test_support.hpp"

namespace demtrack::hid {
namespace {

using Bytes = std::vector<std::uint8_t>;
using demtrack::testing::CollectingSink;
using demtrack::testing::hid_packet;
constexpr double kPi = std::numbers::pi;

// Hand-assembled accelerometer (id 1, m/s² ×10⁻², report interval feature)
// and gyrometer (id 2, no unit = deg/s, ×10⁻¹, timestamp in µs) hub.
const Bytes kHub = {
    0x05, 0x20, 0x09, 0x01, 0xA1, 0x01,  // Sensor page, Usage (Sensor), Application
    0x85, 0x01, 0x09, 0x73, 0xA1, 0x00,  // Report ID 1, Accelerometer 3D, Physical
    0x0A, 0x0E, 0x03, 0x15, 0x00, 0x27, 0xFF, 0xFF, 0xFF,  // Report Interval, 0..0xFFFFFFFF
    0xFF, 0x75, 0x20, 0x95, 0x01, 0x55, 0x00, 0xB1, 0x02,  //   32 bits, exponent 0, Feature
    0x0A, 0x53, 0x04, 0x0A, 0x54, 0x04, 0x0A, 0x55, 0x04,  // Acceleration X, Y, Z
    0x16, 0x01, 0x80, 0x26, 0xFF, 0x7F, 0x75, 0x10, 0x95,  //   -32767..32767, 16 bits,
    0x03, 0x66, 0x11, 0xE0, 0x55, 0x0E, 0x81, 0x02, 0xC0,  //   ×3, m/s², 10⁻², Input; End
    0x85, 0x02, 0x09, 0x76, 0xA1, 0x00,                    // Report ID 2, Gyrometer 3D, Physical
    0x0A, 0x57, 0x04, 0x0A, 0x58, 0x04, 0x0A, 0x59, 0x04,  // Angular velocity X, Y, Z
    0x16, 0x00, 0x80, 0x26, 0xFF, 0x7F, 0x65, 0x00, 0x55,  //   -32768..32767, no unit,
    0x0F, 0x81, 0x02,                                      //   10⁻¹, Input
    0x0A, 0x29, 0x05, 0x15, 0x00, 0x27, 0xFF, 0xFF, 0xFF,  // Timestamp 0..0x7FFFFFFF
    0x7F, 0x75, 0x20, 0x95, 0x01, 0x66, 0x01, 0x10, 0x55,  //   32 bits, s,
    0x0A, 0x81, 0x02, 0xC0, 0xC0,                          //   10⁻⁶, Input; End; End
};

HidSensorLayout layout_of(const Bytes& descriptor, const LayoutOptions& options = {}) {
  LayoutResult r = HidSensorLayout::from_descriptor(descriptor, options);
  EXPECT_TRUE(r.layout.has_value()) << r.error.message;
  return std::move(*r.layout);
}

CodecError layout_error(const Bytes& descriptor) {
  LayoutResult r = HidSensorLayout::from_descriptor(descriptor);
  EXPECT_FALSE(r.layout.has_value());
  return r.error;
}

TEST(HidSensor, GoldenHubMapsFieldsWithUnits) {
  const HidSensorLayout l = layout_of(kHub);
  ASSERT_EQ(l.reports().size(), 2U);
  const SensorReport* acc = l.find(1);
  ASSERT_NE(acc, nullptr);
  EXPECT_EQ(acc->byte_length, 7U);
  ASSERT_TRUE(acc->accel.has_value());
  EXPECT_FALSE(acc->gyro.has_value());
  EXPECT_DOUBLE_EQ((*acc->accel)[0].scale, 0.01);
  EXPECT_EQ((*acc->accel)[2].bit_offset, 32U);
  ASSERT_TRUE(acc->report_interval.has_value());
  EXPECT_EQ(acc->report_interval->report_id, 1);
  EXPECT_EQ(acc->report_interval->byte_length, 5U);
  const SensorReport* gyr = l.find(2);
  ASSERT_NE(gyr, nullptr);
  EXPECT_EQ(gyr->byte_length, 11U);
  EXPECT_DOUBLE_EQ((*gyr->gyro)[1].scale, 0.1 * kPi / 180.0);
  ASSERT_TRUE(gyr->timestamp.has_value());
  EXPECT_EQ(gyr->timestamp->ns_multiplier, 1000);
  EXPECT_FALSE(gyr->report_interval.has_value());
  EXPECT_EQ(acc->sensor, 0);
  EXPECT_EQ(gyr->sensor, 0);
}

TEST(HidSensor, GoldenInputReportsDecode) {
  HidSensorDecoder dec(layout_of(kHub));
  EXPECT_EQ(dec.name(), "hid-sensor");
  CollectingSink sink;
  // X = 1000, Y = -1000, Z = 978 counts of 0.01 m/s².
  dec.decode(hid_packet({0x01, 0xE8, 0x03, 0x18, 0xFC, 0xD2, 0x03}, PacketKind::hid_input, 555),
             sink);
  // X = 900, Y = -900, Z = 0 counts of 0.1 deg/s; timestamp 1 000 000 µs.
  dec.decode(hid_packet({0x02, 0x84, 0x03, 0x7C, 0xFC, 0x00, 0x00, 0x40, 0x42, 0x0F, 0x00}), sink);
  ASSERT_EQ(dec.errors().total(), 0U) << dec.errors().last_message();
  ASSERT_EQ(sink.imu.size(), 2U);
  const ImuSample& a = sink.imu[0];
  EXPECT_EQ(a.device_id, "test-dev");
  EXPECT_EQ(a.host_ns, 555);
  ASSERT_TRUE(a.accel.has_value());
  EXPECT_NEAR(a.accel->x(), 10.0, 1e-12);
  EXPECT_NEAR(a.accel->y(), -10.0, 1e-12);
  EXPECT_NEAR(a.accel->z(), 9.78, 1e-12);
  EXPECT_FALSE(a.gyro.has_value());
  EXPECT_FALSE(a.device_ns.has_value());
  const ImuSample& g = sink.imu[1];
  ASSERT_TRUE(g.gyro.has_value());
  EXPECT_NEAR(g.gyro->x(), kPi / 2, 1e-12);
  EXPECT_NEAR(g.gyro->y(), -kPi / 2, 1e-12);
  EXPECT_EQ(g.gyro->z(), 0.0);
  EXPECT_EQ(g.device_ns, 1'000'000'000);
  EXPECT_FALSE(g.accel.has_value());
}

TEST(HidSensor, ReportIntervalFeatureReport) {
  HidSensorDecoder dec(layout_of(kHub));
  CodecError e;
  // No unit: milliseconds. 20 ms → 20 = 0x14.
  auto bytes = dec.layout().encode_report_interval(1, 20'000'000, e);
  ASSERT_TRUE(bytes.has_value()) << e.message;
  EXPECT_EQ(*bytes, (Bytes{0x01, 0x14, 0x00, 0x00, 0x00}));
  auto ns = dec.layout().decode_report_interval(1, Bytes{0x01, 0xE8, 0x03, 0x00, 0x00}, e);
  ASSERT_TRUE(ns.has_value()) << e.message;
  EXPECT_EQ(*ns, 1'000'000'000);
  // Through the decoder: a feature packet updates the sensor's interval.
  CollectingSink sink;
  EXPECT_FALSE(dec.report_interval_ns(1).has_value());
  dec.decode(hid_packet({0x01, 0x0A, 0x00, 0x00, 0x00}, PacketKind::hid_feature), sink);
  EXPECT_EQ(dec.report_interval_ns(1), 10'000'000);
  EXPECT_TRUE(sink.imu.empty());
  // Errors: wrong length, unknown feature id, no property for the gyro.
  dec.decode(hid_packet({0x01, 0x0A, 0x00, 0x00}, PacketKind::hid_feature), sink);
  EXPECT_EQ(dec.errors()[DecodeError::too_short], 1U);
  dec.decode(hid_packet({0x09, 0x0A, 0x00, 0x00, 0x00}, PacketKind::hid_feature), sink);
  EXPECT_EQ(dec.errors()[DecodeError::unknown_id], 1U);
  EXPECT_FALSE(dec.layout().encode_report_interval(2, 1000, e).has_value());
  EXPECT_EQ(e.kind, DecodeError::unknown_id);
  EXPECT_FALSE(dec.layout().encode_report_interval(1, -5, e).has_value());
  EXPECT_EQ(e.kind, DecodeError::out_of_range);
}

TEST(HidSensor, ReportIntervalKeepsOtherPropertyBytes) {
  const HidSensorLayout l = layout_of(sensor_hub_descriptor());
  CodecError e;
  // Hub feature report: report state u8, power state u8, interval u32, sensitivity u16.
  const Bytes current = {0x02, 0x01, 0x02, 0x64, 0x00, 0x00, 0x00, 0x34, 0x12};
  auto bytes = l.encode_report_interval(kHubGyroReportId, 5'000'000, e, current);
  ASSERT_TRUE(bytes.has_value()) << e.message;
  EXPECT_EQ(*bytes, (Bytes{0x02, 0x01, 0x02, 0x05, 0x00, 0x00, 0x00, 0x34, 0x12}));
  EXPECT_EQ(l.decode_report_interval(kHubGyroReportId, *bytes, e), 5'000'000);
  EXPECT_FALSE(
      l.encode_report_interval(kHubGyroReportId, 5'000'000, e, Bytes{0x02, 0x00}).has_value());
  EXPECT_EQ(e.kind, DecodeError::bad_length);
}

TEST(HidSensor, HubEncodesByteExactReports) {
  const HidSensorLayout l = layout_of(sensor_hub_descriptor());
  CodecError e;
  ImuSample s;
  s.accel = Eigen::Vector3d(9.80665, 0.0, -9.80665);  // ±1000 mg
  s.device_ns = 1'234'000'000;                        // 1234 ms
  auto bytes = l.encode_input(kHubAccelReportId, s, e);
  ASSERT_TRUE(bytes.has_value()) << e.message;
  EXPECT_EQ(*bytes,
            (Bytes{0x01, 0x00, 0x00, 0xE8, 0x03, 0x00, 0x00, 0x18, 0xFC, 0xD2, 0x04, 0x00, 0x00}));
  ImuSample q;
  q.orientation = Eigen::Quaterniond(0.5, 0.5, -0.5, 0.5);  // w, x, y, z
  bytes = l.encode_input(kHubOrientationReportId, q, e);
  ASSERT_TRUE(bytes.has_value());
  // x, y, z, w = 5000, -5000, 5000, 5000 counts of 10⁻⁴.
  EXPECT_EQ(*bytes, (Bytes{0x04, 0x00, 0x00, 0x88, 0x13, 0x78, 0xEC, 0x88, 0x13, 0x88, 0x13}));
}

TEST(HidSensor, RoundTripsEverySampleType) {
  HidSensorDecoder dec(layout_of(sensor_hub_descriptor()));
  const HidSensorLayout& l = dec.layout();
  ImuSample s;
  s.accel = Eigen::Vector3d(0.123, -4.56, 9.81);
  s.gyro = Eigen::Vector3d(1.5, -0.25, 3.0);
  s.mag = Eigen::Vector3d(22.5, -7.3, 41.0);
  s.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()));
  s.device_ns = 987'654'321'000;  // µs-exact for the gyro timestamp
  const auto reports = l.encode(s);
  ASSERT_EQ(reports.size(), 4U);
  CollectingSink sink;
  for (const auto& r : reports) dec.decode(hid_packet(r), sink);
  ASSERT_EQ(dec.errors().total(), 0U) << dec.errors().last_message();
  ASSERT_EQ(sink.imu.size(), 4U);
  const ImuSample& a = sink.imu[0];
  ASSERT_TRUE(a.accel);
  EXPECT_LE((*a.accel - *s.accel).cwiseAbs().maxCoeff(), 0.5 * 9.80665e-3);
  ASSERT_TRUE(a.device_ns);
  EXPECT_EQ(*a.device_ns, 987'654'000'000);  // whole ms
  const ImuSample& g = sink.imu[1];
  ASSERT_TRUE(g.gyro);
  EXPECT_LE((*g.gyro - *s.gyro).cwiseAbs().maxCoeff(), 0.5e-3 + 1e-15);
  EXPECT_EQ(g.device_ns, s.device_ns);  // 32-bit µs: 987654321 fits
  const ImuSample& m = sink.imu[2];
  ASSERT_TRUE(m.mag);
  EXPECT_EQ(m.mag_unit, MagUnit::microtesla);
  EXPECT_LE((*m.mag - *s.mag).cwiseAbs().maxCoeff(), 0.05 + 1e-12);
  const ImuSample& o = sink.imu[3];
  ASSERT_TRUE(o.orientation);
  EXPECT_NEAR(std::abs(o.orientation->dot(*s.orientation)), 1.0, 1e-7);
  EXPECT_NEAR(o.orientation->norm(), 1.0, 1e-15);
  EXPECT_EQ(o.frame, EarthFrame::enu);
  // Re-encoding the decoded samples gives the same bytes.
  // (Not the accelerometer, whose timestamp was rounded to ms, nor the
  // quaternion, which decoding normalizes.)
  for (std::size_t i : {1, 2}) {
    CodecError e;
    auto again = l.encode_input(reports[i][0], sink.imu[i], e);
    ASSERT_TRUE(again.has_value());
    EXPECT_EQ(*again, reports[i]) << i;
  }
}

TEST(HidSensor, EncoderSaturatesAndRejectsNonFinite) {
  const HidSensorLayout l = layout_of(kHub);
  CodecError e;
  ImuSample s;
  s.accel = Eigen::Vector3d(1e9, -1e9, 0.0);
  auto bytes = l.encode_input(1, s, e);
  ASSERT_TRUE(bytes.has_value());
  EXPECT_EQ(*bytes, (Bytes{0x01, 0xFF, 0x7F, 0x01, 0x80, 0x00, 0x00}));
  s.accel = Eigen::Vector3d(std::nan(""), 0.0, 0.0);
  EXPECT_FALSE(l.encode_input(1, s, e).has_value());
  EXPECT_EQ(e.kind, DecodeError::non_finite);
  EXPECT_FALSE(l.encode_input(9, s, e).has_value());
  EXPECT_EQ(e.kind, DecodeError::unknown_id);
  // encode() only emits reports of the sample's sensor that carry its data.
  ImuSample gyro_only;
  gyro_only.gyro = Eigen::Vector3d(0, 0, 1);
  const auto reports = l.encode(gyro_only);
  ASSERT_EQ(reports.size(), 1U);
  EXPECT_EQ(reports[0][0], 2);
  gyro_only.sensor = 1;
  EXPECT_TRUE(l.encode(gyro_only).empty());
}

TEST(HidSensor, NullStateMeansNoReading) {
  HidSensorDecoder dec(layout_of(sensor_hub_descriptor()));
  CollectingSink sink;
  ImuSample none;
  CodecError e;
  auto bytes = dec.layout().encode_input(kHubCompassReportId, none, e);
  ASSERT_TRUE(bytes.has_value());
  // -32768 is outside -32767..32767: the field's null value.
  EXPECT_EQ(*bytes, (Bytes{0x03, 0x00, 0x00, 0x00, 0x80, 0x00, 0x80, 0x00, 0x80}));
  dec.decode(hid_packet(*bytes), sink);
  EXPECT_TRUE(sink.imu.empty());
  EXPECT_EQ(dec.errors().total(), 0U);
  // The accelerometer has no null state: -32768 there is an error.
  dec.decode(
      hid_packet({0x01, 0x00, 0x00, 0x00, 0x80, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00}),
      sink);
  EXPECT_EQ(dec.errors()[DecodeError::out_of_range], 1U);
  EXPECT_NE(dec.errors().last_message().find("-32768"), std::string::npos)
      << dec.errors().last_message();
  EXPECT_TRUE(sink.imu.empty());
}

TEST(HidSensor, BadReportsAreCountedNotDecoded) {
  HidSensorDecoder dec(layout_of(kHub));
  CollectingSink sink;
  dec.decode(hid_packet({}), sink);
  dec.decode(hid_packet({0x01, 0xE8, 0x03, 0x18, 0xFC, 0xD2}), sink);
  dec.decode(hid_packet({0x01, 0xE8, 0x03, 0x18, 0xFC, 0xD2, 0x03, 0x00}), sink);
  dec.decode(hid_packet({0x05, 0xE8, 0x03, 0x18, 0xFC, 0xD2, 0x03}), sink);
  dec.decode(hid_packet({0x01, 0xE8, 0x03, 0x18, 0xFC, 0xD2, 0x03}, PacketKind::usb_in), sink);
  dec.decode(hid_packet({0x01, 0x00, 0x80, 0x00, 0x00, 0x00, 0x00}), sink);  // -32768 < -32767
  EXPECT_TRUE(sink.imu.empty());
  EXPECT_EQ(dec.errors()[DecodeError::too_short], 2U);
  EXPECT_EQ(dec.errors()[DecodeError::too_long], 1U);
  EXPECT_EQ(dec.errors()[DecodeError::unknown_id], 1U);
  EXPECT_EQ(dec.errors()[DecodeError::unsupported], 1U);
  EXPECT_EQ(dec.errors()[DecodeError::out_of_range], 1U);
  EXPECT_EQ(dec.errors().total(), 6U);
}

TEST(HidSensor, UnitsAndExponentsConvertToSi) {
  struct Case {
    std::uint16_t collection, x;
    std::uint32_t unit;
    std::int32_t exponent;
    double expected_scale;
  };
  const Case cases[] = {
      {0x73, 0x0453, 0, 0, 9.80665},
      {0x73, 0x0453, sensor::unit::kLinuxMetersPerSecondSquared, -1, 0.1},
      {0x73, 0x0453, sensor::unit::kLinuxG, -3, 9.80665e-3},
      {0x76, 0x0457, 0, -2, kPi / 180.0 * 0.01},
      {0x76, 0x0457, sensor::unit::kDegreesPerSecond, 0, kPi / 180.0},
      {0x76, 0x0457, sensor::unit::kLinuxDegreesPerSecond, 1, kPi / 18.0},
      {0x76, 0x0457, sensor::unit::kLinuxRadiansPerSecond, 0, 1.0},
      {0x83, 0x0485, 0, 0, 0.1},                              // mG
      {0x83, 0x0485, sensor::unit::kLinuxGauss, -5, 100e-5},  // 10 µG
  };
  for (const Case& c : cases) {
    DescriptorBuilder b;
    b.usage_page(0x20).usage(c.collection).collection(CollectionType::physical);
    b.usage(c.x)
        .usage(static_cast<std::uint16_t>(c.x + 1))
        .usage(static_cast<std::uint16_t>(c.x + 2));
    b.logical_min(-100).logical_max(100).report_size(8).report_count(3).unit(c.unit).unit_exponent(
        c.exponent);
    b.input(flags::variable).end_collection();
    const HidSensorLayout l = layout_of(b.bytes());
    ASSERT_EQ(l.reports().size(), 1U);
    const SensorReport& r = l.reports()[0];
    EXPECT_FALSE(l.numbered());
    EXPECT_EQ(r.byte_length, 3U);  // unnumbered: no id byte
    const auto& ch = r.accel ? *r.accel : r.gyro ? *r.gyro : *r.mag;
    EXPECT_NEAR(ch[0].scale, c.expected_scale, 1e-15 * c.expected_scale)
        << c.collection << " " << c.unit;
    // Unnumbered decode: 3 bytes, X = -100 counts.
    ImuSample out;
    CodecError e;
    ASSERT_TRUE(l.decode_input(Bytes{0x9C, 0x00, 0x01}, out, e)) << e.message;
    const auto& v = out.accel ? *out.accel : out.gyro ? *out.gyro : *out.mag;
    EXPECT_NEAR(v.x(), -100 * c.expected_scale, 1e-12 * 100 * c.expected_scale);
    EXPECT_NEAR(v.z(), c.expected_scale, 1e-12 * c.expected_scale);
  }
}

TEST(HidSensor, QuaternionOrderOption) {
  DescriptorBuilder b;
  b.usage_page(0x20).usage(0x8A).collection(CollectionType::physical).usage(0x0483);
  b.logical_min(-127).logical_max(127).report_size(8).report_count(4).unit_exponent(-2).input(
      flags::variable);
  b.end_collection();
  const Bytes report = {100, 0, 0, 0};  // first element 1.0, the rest 0
  ImuSample out;
  CodecError e;
  ASSERT_TRUE(layout_of(b.bytes()).decode_input(report, out, e));
  EXPECT_EQ(out.orientation->x(), 1.0);  // (x, y, z, w): a 180° turn about x
  EXPECT_EQ(out.orientation->w(), 0.0);
  LayoutOptions wxyz;
  wxyz.quaternion_order = QuaternionOrder::wxyz;
  ASSERT_TRUE(layout_of(b.bytes(), wxyz).decode_input(report, out, e));
  EXPECT_EQ(out.orientation->w(), 1.0);
  EXPECT_EQ(out.orientation->x(), 0.0);
  // A zero quaternion cannot be normalized.
  EXPECT_FALSE(layout_of(b.bytes()).decode_input(Bytes{0, 0, 0, 0}, out, e));
  EXPECT_EQ(e.kind, DecodeError::out_of_range);
  // A field of whole units cannot hold (0.5, 0.5, 0.5, 0.5): every element
  // rounds to 0, so the encoder refuses instead of emitting it.
  DescriptorBuilder coarse;
  coarse.usage_page(0x20).usage(0x0483).logical_min(-1).logical_max(1).report_size(8).report_count(
      4);
  coarse.input(flags::variable);
  ImuSample s;
  s.orientation = Eigen::Quaterniond(0.5, 0.5, 0.5, 0.5);
  EXPECT_FALSE(layout_of(coarse.bytes()).encode_input(0, s, e).has_value());
  EXPECT_EQ(e.kind, DecodeError::out_of_range);
  s.orientation = Eigen::Quaterniond(0.8, 0.6, 0.0, 0.0);
  const auto ok = layout_of(coarse.bytes()).encode_input(0, s, e);
  ASSERT_TRUE(ok.has_value());
  EXPECT_EQ(*ok, (Bytes{0x01, 0x00, 0x00, 0x01}));  // x, y, z, w = 1, 0, 0, 1
}

TEST(HidSensor, SeveralSensorsOfOneKindGetTheirOwnIndex) {
  DescriptorBuilder b;
  b.usage_page(0x20);
  for (std::uint8_t id : {1, 2}) {
    b.report_id(id)
        .usage(0x73)
        .collection(CollectionType::physical)
        .usage_min(0x0453)
        .usage_max(0x0455);
    b.logical_min(-100)
        .logical_max(100)
        .report_size(8)
        .report_count(3)
        .input(flags::variable)
        .end_collection();
  }
  HidSensorDecoder dec(layout_of(b.bytes()));
  EXPECT_EQ(dec.layout().find(1)->sensor, 0);
  EXPECT_EQ(dec.layout().find(2)->sensor, 1);
  ImuSample s;
  s.sensor = 1;
  s.accel = Eigen::Vector3d(9.80665, 0, 0);
  const auto reports = dec.layout().encode(s);
  ASSERT_EQ(reports.size(), 1U);
  EXPECT_EQ(reports[0], (Bytes{0x02, 0x01, 0x00, 0x00}));
  CollectingSink sink;
  dec.decode(hid_packet(reports[0]), sink);
  ASSERT_EQ(sink.imu.size(), 1U);
  EXPECT_EQ(sink.imu[0].sensor, 1);
}

Bytes accel_descriptor(int axes, std::uint32_t unit = 0, std::uint32_t size = 16,
                       int count_override = -1) {
  DescriptorBuilder b;
  b.usage_page(0x20).usage(0x73).collection(CollectionType::physical);
  for (int i = 0; i < axes; ++i) b.usage(static_cast<std::uint16_t>(0x0453 + i));
  b.logical_min(-1000).logical_max(1000).report_size(size);
  b.report_count(static_cast<std::uint32_t>(count_override >= 0 ? count_override : axes))
      .unit(unit);
  b.input(flags::variable).end_collection();
  return b.bytes();
}

TEST(HidSensor, LyingOrUnsupportedDescriptorsAreRejected) {
  CodecError e = layout_error(accel_descriptor(2));
  EXPECT_EQ(e.kind, DecodeError::unsupported);
  EXPECT_NE(e.message.find("2 of the 3 axes"), std::string::npos) << e.message;
  // X, Y, Z, and a fourth element that repeats Z.
  e = layout_error(accel_descriptor(3, 0, 16, 4));
  EXPECT_EQ(e.kind, DecodeError::bad_descriptor);
  EXPECT_NE(e.message.find("appears twice"), std::string::npos) << e.message;
  e = layout_error(accel_descriptor(3, 0x1234));
  EXPECT_EQ(e.kind, DecodeError::unsupported);
  EXPECT_NE(e.message.find("0x1234"), std::string::npos) << e.message;
  e = layout_error(accel_descriptor(3, 0, 72));
  EXPECT_EQ(e.kind, DecodeError::unsupported);
  e = layout_error(Bytes{0x05, 0x20, 0x09, 0x73, 0xA1, 0x00});
  EXPECT_EQ(e.kind, DecodeError::bad_descriptor);
  EXPECT_NE(e.message.find("unbalanced collections"), std::string::npos) << e.message;
  e = layout_error(DescriptorBuilder{}
                       .usage_page(1)
                       .usage(0x30)
                       .report_size(8)
                       .report_count(1)
                       .input(2)
                       .bytes());
  EXPECT_EQ(e.kind, DecodeError::bad_descriptor);
  EXPECT_NE(e.message.find("no input report"), std::string::npos) << e.message;
  // Quaternion with three elements.
  DescriptorBuilder q3;
  q3.usage_page(0x20)
      .usage(0x0483)
      .logical_min(-1)
      .logical_max(1)
      .report_size(8)
      .report_count(3)
      .input(2);
  e = layout_error(q3.bytes());
  EXPECT_EQ(e.kind, DecodeError::unsupported);
  // Logical minimum above the maximum.
  DescriptorBuilder inverted;
  inverted.usage_page(0x20).usage_min(0x0453).usage_max(0x0455).logical_min(10).logical_max(5);
  inverted.report_size(8).report_count(3).input(2);
  e = layout_error(inverted.bytes());
  EXPECT_EQ(e.kind, DecodeError::bad_descriptor);
  EXPECT_NE(e.message.find("above maximum"), std::string::npos) << e.message;
}

}  // namespace
}  // namespace demtrack::hid
