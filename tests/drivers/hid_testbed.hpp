// The HID transport's behaviour tests are written once
// (hid_transport_cases.cpp) over this interface and run on two testbeds:
// umockdev's emulated hidraw (tier 1, hid_umockdev_test.cpp) and the guest
// kernel's uhid (tier 2, tests/vm/vm_hid_transport_test.cpp). Where the two
// honestly differ (a USB parent or none, whether hid-core checks reports
// against the descriptor), the testbed says so and the cases pin both
// outcomes, so a mock that drifts from the kernel fails.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "tests/drivers/testbed_suite.hpp"

namespace demtrack::drivers::test_support {

/// Every testbed emulates the same glove ids (5DT DG5 Ultra, wired).
inline constexpr std::uint16_t kDg5Vid = 0x5D70;
inline constexpr std::uint16_t kDg5Pid = 0x0011;
inline constexpr const char* kDg5Product = "Data Glove 5 Ultra";

/// Vendor page 0xFF00 usage 1; numbered: input id 1 (8 data bytes),
/// output id 2 (4), feature id 3 (4).
inline const Bytes& dg5_report_descriptor() {
  static const Bytes rd = {0x06, 0x00, 0xFF, 0x09, 0x01, 0xA1, 0x01, 0x85, 0x01, 0x15,
                           0x00, 0x26, 0xFF, 0x00, 0x75, 0x08, 0x95, 0x08, 0x09, 0x02,
                           0x81, 0x02, 0x85, 0x02, 0x95, 0x04, 0x09, 0x03, 0x91, 0x02,
                           0x85, 0x03, 0x95, 0x04, 0x09, 0x04, 0xB1, 0x02, 0xC0};
  return rd;
}

/// One device to emulate.
struct HidDeviceSpec {
  std::string serial;  ///< HID_UNIQ: hidapi's serial number string
  std::string port;    ///< where it is plugged ("1-2")
  Bytes report_descriptor = dg5_report_descriptor();
  /// What a feature GET answers, by report id (byte 0 = the id).
  std::map<std::uint8_t, Bytes> features;
};

/// A device a testbed emulates, seen from the device's side.
class EmulatedHid {
 public:
  virtual ~EmulatedHid() = default;
  /// Its /dev/hidrawN.
  virtual std::string node() const = 0;
  /// Sends one input report (byte 0 is the id for numbered reports).
  virtual bool send_input(const Bytes& report) = 0;
  /// Output reports and feature SETs the host wrote, in order.
  virtual std::vector<Bytes> outputs() const = 0;
  virtual std::vector<Bytes> feature_sets() const = 0;
  /// The node goes away (reads fail), as when the cable is pulled.
  virtual void unplug() = 0;
  /// The same device (same serial) is back; possibly on another port.
  virtual void replug() = 0;
};

class HidTestbed : public TransportTestbed {
 public:
  /// Adds a device; it stays owned by the testbed.
  virtual EmulatedHid& add(const HidDeviceSpec& spec) = 0;
  /// True when hidraw sits under a USB interface: an interface number,
  /// the USB manufacturer string, and ":if0" in the device id. uhid
  /// devices have no USB parent.
  virtual bool behind_usb_interface() const = 0;
  /// True when hid-core checks input reports against the descriptor and
  /// drops the short ones and those with an undeclared id before hidraw
  /// sees them (the kernel does; the mock hands hidraw everything).
  virtual bool drops_undeclared_reports() const = 0;
};

/// The cases of hid_transport_cases.cpp (see testbed_suite.hpp).
using HidTier = Tier<HidTestbed>;
class HidTransport : public TestbedSuite<HidTestbed> {};

}  // namespace demtrack::drivers::test_support
