// A realistic HID sensor-hub report descriptor, built item by item, for
// the simulator and for tests: one Application collection (Sensor) with
// one Physical collection per sensor, each with its own report id, a
// feature report of properties (report state and power state as NAry
// selector arrays, report interval, change sensitivity) and an input
// report (sensor state and event selector arrays, then the data fields).
//
// Input reports (numbered, byte 0 = id; every one starts with the sensor
// state and sensor event bytes), data fields in order:
//   id 1 accelerometer 3D: X/Y/Z int16, no unit (g), exponent -3 (1 mg);
//        timestamp u32, no unit (s), exponent -3 (1 ms)           → 13 bytes
//   id 2 gyrometer 3D: X/Y/Z int16, rad/s, exponent -3 (1 mrad/s);
//        timestamp u32, s, exponent -6 (1 µs)                      → 13 bytes
//   id 3 compass 3D: X/Y/Z int16, Gauss, exponent -3 (1 mG = 0.1 µT),
//        null state (out of range = no reading)                    →  9 bytes
//   id 4 device orientation: quaternion 4 × int16 (x, y, z, w),
//        exponent -4, logical ±10000                               → 11 bytes
// Feature reports (same ids): report state u8 (array), power state u8
// (array), report interval u32 ms, sensitivity u16               →  9 bytes
#pragma once

#include <cstdint>
#include <vector>

namespace demtrack::hid {

struct SensorHubOptions {
  bool accelerometer = true;
  bool gyrometer = true;
  bool compass = true;
  bool orientation = true;
};

/// Report ids the hub descriptor uses.
inline constexpr std::uint8_t kHubAccelReportId = 1;
inline constexpr std::uint8_t kHubGyroReportId = 2;
inline constexpr std::uint8_t kHubCompassReportId = 3;
inline constexpr std::uint8_t kHubOrientationReportId = 4;

std::vector<std::uint8_t> sensor_hub_descriptor(const SensorHubOptions& options = {});

}  // namespace demtrack::hid
