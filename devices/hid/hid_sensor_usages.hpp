// HID Sensor usage page (0x20) usages and unit codes used by the HID
// Sensor codec (PROTOCOLS.md §4; HID Sensor Usages, HUTRR39). Usages are
// in the extended form (page << 16 | id).
#pragma once

#include <cstdint>

namespace demtrack::hid::sensor {

inline constexpr std::uint16_t kPage = 0x20;

// Sensor collections.
inline constexpr std::uint32_t kSensorCollection = 0x200001;
inline constexpr std::uint32_t kAccelerometer3D = 0x200073;
inline constexpr std::uint32_t kGyrometer3D = 0x200076;
inline constexpr std::uint32_t kCompass3D = 0x200083;
inline constexpr std::uint32_t kDeviceOrientation = 0x20008A;

// Data fields (input reports).
inline constexpr std::uint32_t kSensorState = 0x200201;
inline constexpr std::uint32_t kSensorEvent = 0x200202;
inline constexpr std::uint32_t kAccelerationX = 0x200453;
inline constexpr std::uint32_t kAccelerationY = 0x200454;
inline constexpr std::uint32_t kAccelerationZ = 0x200455;
inline constexpr std::uint32_t kAngularVelocityX = 0x200457;
inline constexpr std::uint32_t kAngularVelocityY = 0x200458;
inline constexpr std::uint32_t kAngularVelocityZ = 0x200459;
inline constexpr std::uint32_t kMagneticFluxX = 0x200485;
inline constexpr std::uint32_t kMagneticFluxY = 0x200486;
inline constexpr std::uint32_t kMagneticFluxZ = 0x200487;
inline constexpr std::uint32_t kQuaternion = 0x200483;
inline constexpr std::uint32_t kTimestamp = 0x200529;

// Properties (feature reports).
inline constexpr std::uint32_t kReportInterval = 0x20030E;
inline constexpr std::uint32_t kReportState = 0x200316;
inline constexpr std::uint32_t kPowerState = 0x200319;
/// ORed into a data-field usage: "change sensitivity, absolute".
inline constexpr std::uint32_t kModSensitivityAbs = 0x1000;

/// Unit item values. The HID Sensor Usages document gives units as the
/// bytes that follow the Unit prefix (m/s²: 0x66 0x11 0xE0), so a parser
/// reading the data little-endian sees 0xE011 (SI linear, length¹,
/// time⁻²). The Linux headers (hid-sensor-ids.h) write the same bytes as
/// one big-endian number (0x11E0) and compare that against the parsed
/// value, and they add one-byte codes the HID unit system cannot express
/// (g 0x1A, deg/s 0x15, ms 0x19). The codec accepts both spellings.
namespace unit {
inline constexpr std::uint32_t kNone = 0;
inline constexpr std::uint32_t kMetersPerSecondSquared = 0xE011;  // bytes 0x11 0xE0
inline constexpr std::uint32_t kRadiansPerSecond = 0xF012;        // bytes 0x12 0xF0
inline constexpr std::uint32_t kDegreesPerSecond = 0xF014;        // bytes 0x14 0xF0
inline constexpr std::uint32_t kGauss = 0x00F0E101;               // bytes 0x01 0xE1 0xF0 0x00
inline constexpr std::uint32_t kSecond = 0x1001;                  // bytes 0x01 0x10
// Linux spellings.
inline constexpr std::uint32_t kLinuxMetersPerSecondSquared = 0x11E0;
inline constexpr std::uint32_t kLinuxG = 0x1A;
inline constexpr std::uint32_t kLinuxRadiansPerSecond = 0x12F0;
inline constexpr std::uint32_t kLinuxDegreesPerSecond = 0x15;
inline constexpr std::uint32_t kLinuxGauss = 0x01E1F000;
inline constexpr std::uint32_t kLinuxSecond = 0x0110;
inline constexpr std::uint32_t kLinuxMillisecond = 0x19;
}  // namespace unit

}  // namespace demtrack::hid::sensor
