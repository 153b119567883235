// Fixed HID devices the guest tests emulate (over uhid and as a USB HID
// gadget), until devices/ ships the simulated glove's and HID IMU's own
// descriptors. Both follow the conventions of PROTOCOLS.md: the glove is
// unnumbered (64-byte input reports, no id byte, like the 5DT Data Glove
// Ultra), the IMU is numbered (id 1 input, id 2 feature, id 3 output).
#pragma once

#include <cstdint>
#include <vector>

namespace demtrack::vm {

/// 5DT-style glove: VID 0x5D70, PID 0x0000 (DG14 right, wired).
inline constexpr std::uint16_t kGloveVid = 0x5D70;
inline constexpr std::uint16_t kGlovePid = 0x0000;
inline constexpr std::size_t kGloveInputBytes = 64;
inline constexpr std::size_t kGloveFeatureBytes = 8;

/// Vendor page, one application collection: a 64-byte input report and
/// an 8-byte feature report, both unnumbered.
inline const std::vector<std::uint8_t>& glove_report_descriptor() {
  static const std::vector<std::uint8_t> rd = {
      0x06, 0x00, 0xFF,  // Usage Page (Vendor 0xFF00)
      0x09, 0x01,        // Usage (1)
      0xA1, 0x01,        // Collection (Application)
      0x15, 0x00,        //   Logical Minimum (0)
      0x26, 0xFF, 0x00,  //   Logical Maximum (255)
      0x75, 0x08,        //   Report Size (8)
      0x95, 0x40,        //   Report Count (64)
      0x09, 0x02,        //   Usage (2)
      0x81, 0x02,        //   Input (Data, Var, Abs)
      0x95, 0x08,        //   Report Count (8)
      0x09, 0x03,        //   Usage (3)
      0xB1, 0x02,        //   Feature (Data, Var, Abs)
      0xC0,              // End Collection
  };
  return rd;
}

/// A HID IMU with numbered reports: VID 0x1209 (pid.codes test range).
inline constexpr std::uint16_t kImuVid = 0x1209;
inline constexpr std::uint16_t kImuPid = 0x0001;
inline constexpr std::uint8_t kImuInputId = 1;     ///< 12 data bytes
inline constexpr std::uint8_t kImuFeatureId = 2;   ///< 4 data bytes
inline constexpr std::uint8_t kImuOutputId = 3;    ///< 2 data bytes
inline constexpr std::size_t kImuInputBytes = 13;  ///< with the id byte

inline const std::vector<std::uint8_t>& imu_report_descriptor() {
  static const std::vector<std::uint8_t> rd = {
      0x06, 0x00, 0xFF,  // Usage Page (Vendor 0xFF00)
      0x09, 0x10,        // Usage (0x10)
      0xA1, 0x01,        // Collection (Application)
      0x15, 0x00,        //   Logical Minimum (0)
      0x26, 0xFF, 0x00,  //   Logical Maximum (255)
      0x75, 0x08,        //   Report Size (8)
      0x85, 0x01,        //   Report ID (1)
      0x95, 0x0C,        //   Report Count (12)
      0x09, 0x11,        //   Usage (0x11)
      0x81, 0x02,        //   Input (Data, Var, Abs)
      0x85, 0x02,        //   Report ID (2)
      0x95, 0x04,        //   Report Count (4)
      0x09, 0x12,        //   Usage (0x12)
      0xB1, 0x02,        //   Feature (Data, Var, Abs)
      0x85, 0x03,        //   Report ID (3)
      0x95, 0x02,        //   Report Count (2)
      0x09, 0x13,        //   Usage (0x13)
      0x91, 0x02,        //   Output (Data, Var, Abs)
      0xC0,              // End Collection
  };
  return rd;
}

/// Input report number `seq` of the glove: a recognisable pattern whose
/// first four bytes are the big-endian sequence number.
inline std::vector<std::uint8_t> glove_report(std::uint32_t seq) {
  std::vector<std::uint8_t> r(kGloveInputBytes);
  r[0] = static_cast<std::uint8_t>(seq >> 24);
  r[1] = static_cast<std::uint8_t>(seq >> 16);
  r[2] = static_cast<std::uint8_t>(seq >> 8);
  r[3] = static_cast<std::uint8_t>(seq);
  for (std::size_t i = 4; i < r.size(); ++i) r[i] = static_cast<std::uint8_t>(seq * 7 + i);
  return r;
}

/// The sequence number glove_report() put into a report.
inline std::uint32_t glove_report_seq(const std::uint8_t* r) {
  return (static_cast<std::uint32_t>(r[0]) << 24) | (static_cast<std::uint32_t>(r[1]) << 16) |
         (static_cast<std::uint32_t>(r[2]) << 8) | r[3];
}

}  // namespace demtrack::vm
