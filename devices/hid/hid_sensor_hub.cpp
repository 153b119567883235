#include "devices/hid/hid_sensor_hub.hpp"

#include "devices/hid/hid_descriptor_builder.hpp"
#include "devices/hid/hid_sensor_usages.hpp"

namespace demtrack::hid {

namespace {

constexpr std::uint32_t kVar = flags::variable;
constexpr std::uint32_t kArr = 0;

std::uint16_t id_of(std::uint32_t extended) {
  return static_cast<std::uint16_t>(extended & 0xFFFFU);
}

// NAry property/data field: one u8 whose value selects one of `n` selector usages.
void selector(DescriptorBuilder& b, std::uint16_t field, std::uint16_t first_selector, int n,
              bool input) {
  b.logical_min(0).logical_max(n - 1).report_size(8).report_count(1);
  b.usage(field).collection(CollectionType::logical);
  for (int i = 0; i < n; ++i) b.usage(static_cast<std::uint16_t>(first_selector + i));
  if (input) {
    b.input(kArr);
  } else {
    b.feature(kArr);
  }
  b.end_collection();
}

void properties(DescriptorBuilder& b, std::uint16_t data_field) {
  selector(b, id_of(sensor::kReportState), 0x0840, 6, false);
  selector(b, id_of(sensor::kPowerState), 0x0850, 6, false);
  b.usage(id_of(sensor::kReportInterval))
      .logical_min(0)
      .logical_max(0xFFFFFFFF)
      .report_size(32)
      .report_count(1)
      .unit_exponent(0)
      .feature(kVar);
  b.usage(static_cast<std::uint16_t>(data_field | sensor::kModSensitivityAbs))
      .logical_max(0xFFFF)
      .report_size(16)
      .unit_exponent(-2)
      .feature(kVar);
}

void states(DescriptorBuilder& b) {
  selector(b, id_of(sensor::kSensorState), 0x0800, 7, true);
  selector(b, id_of(sensor::kSensorEvent), 0x0810, 17, true);
}

void open_sensor(DescriptorBuilder& b, std::uint8_t id, std::uint32_t sensor_usage) {
  b.report_id(id)
      .usage_page(sensor::kPage)
      .usage(id_of(sensor_usage))
      .collection(CollectionType::physical);
}

}  // namespace

std::vector<std::uint8_t> sensor_hub_descriptor(const SensorHubOptions& o) {
  DescriptorBuilder b;
  b.usage_page(sensor::kPage)
      .usage(id_of(sensor::kSensorCollection))
      .collection(CollectionType::application);

  if (o.accelerometer) {
    open_sensor(b, kHubAccelReportId, sensor::kAccelerometer3D);
    properties(b, 0x0452);
    states(b);
    b.usage(id_of(sensor::kAccelerationX))
        .usage(id_of(sensor::kAccelerationY))
        .usage(id_of(sensor::kAccelerationZ));
    b.logical_min(-32767)
        .logical_max(32767)
        .report_size(16)
        .report_count(3)
        .unit(0)
        .unit_exponent(-3)
        .input(kVar);
    b.usage(id_of(sensor::kTimestamp))
        .logical_min(0)
        .logical_max(0xFFFFFFFF)
        .report_size(32)
        .report_count(1);
    b.unit_exponent(-3).input(kVar);
    b.end_collection();
  }
  if (o.gyrometer) {
    open_sensor(b, kHubGyroReportId, sensor::kGyrometer3D);
    properties(b, 0x0456);
    states(b);
    // Push/Pop keep the unit and exponent local to the data fields.
    b.push();
    b.usage(id_of(sensor::kAngularVelocityX))
        .usage(id_of(sensor::kAngularVelocityY))
        .usage(id_of(sensor::kAngularVelocityZ));
    b.logical_min(-32767).logical_max(32767).report_size(16).report_count(3);
    b.unit(sensor::unit::kRadiansPerSecond).unit_exponent(-3).input(kVar);
    b.usage(id_of(sensor::kTimestamp))
        .logical_min(0)
        .logical_max(0xFFFFFFFF)
        .report_size(32)
        .report_count(1);
    b.unit(sensor::unit::kSecond).unit_exponent(-6).input(kVar);
    b.pop();
    b.end_collection();
  }
  if (o.compass) {
    open_sensor(b, kHubCompassReportId, sensor::kCompass3D);
    properties(b, 0x0484);
    states(b);
    // Usage Minimum/Maximum instead of three Usage items.
    b.usage_min(id_of(sensor::kMagneticFluxX)).usage_max(id_of(sensor::kMagneticFluxZ));
    b.logical_min(-32767).logical_max(32767).report_size(16).report_count(3);
    b.unit(sensor::unit::kGauss).unit_exponent(-3).input(kVar | flags::null_state);
    b.unit(0);
    b.end_collection();
  }
  if (o.orientation) {
    open_sensor(b, kHubOrientationReportId, sensor::kDeviceOrientation);
    properties(b, 0x0470);
    states(b);
    b.usage(id_of(sensor::kQuaternion));
    b.logical_min(-10000)
        .logical_max(10000)
        .report_size(16)
        .report_count(4)
        .unit_exponent(-4)
        .input(kVar);
    b.end_collection();
  }
  b.end_collection();
  return b.bytes();
}

}  // namespace demtrack::hid
