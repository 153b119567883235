// A simulated HID Sensor hub IMU (usage page 0x20): the report descriptor
// of devices/hid/hid_sensor_hub.hpp and, per sample, one numbered input report
// per sensor (accelerometer, gyrometer, compass, device orientation, in
// that order, each 0.1 ms after the previous one on the link). Values are
// encoded through the layout parsed from that same descriptor, so they
// carry its resolutions (1 mg, 1 mrad/s, 0.1 µT, 1e-4).
//
// Timestamps: each report's timestamp field counts the device clock in
// its own unit (accelerometer ms, gyrometer µs) and wraps at the field's
// width, as a free-running hardware counter does.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "devices/hid/hid_sensor.hpp"
#include "devices/hid/hid_sensor_hub.hpp"
#include "sim/devices/sim_device_link.hpp"

namespace demtrack::sim {

class SimHidSensorDevice {
 public:
  /// Throws std::invalid_argument when the hub descriptor does not parse
  /// (a bug in the builder, never the caller's input).
  explicit SimHidSensorDevice(hid::SensorHubOptions options = {});

  const std::vector<std::uint8_t>& report_descriptor() const { return descriptor_; }
  const hid::HidSensorLayout& layout() const { return layout_; }

  /// Appends the sample's input reports to `out`. Empty string on
  /// success, else why (nothing appended).
  std::string emit(const ImuSample& sample, double sample_t, SimLink& link,
                   std::vector<Packet>& out);

 private:
  std::vector<std::uint8_t> descriptor_;
  hid::HidSensorLayout layout_;
  std::vector<std::vector<std::uint8_t>> reports_;
};

}  // namespace demtrack::sim
