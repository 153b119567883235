// The USB transport's behaviour tests are written once
// (usb_transport_cases.cpp) over this interface and run on two testbeds:
// umockdev's emulated usbfs (tier 1, usb_umockdev_test.cpp) and a
// FunctionFS gadget on the guest kernel's dummy_hcd (tier 2,
// tests/vm/vm_usb_transport_test.cpp).
#pragma once

#include <cstdint>
#include <future>
#include <string>
#include <vector>

#include "tests/drivers/testbed_suite.hpp"

namespace demtrack::drivers::test_support {

/// Every testbed emulates an Xsens MTi-G-700: one vendor-class interface
/// with a bulk IN and a bulk OUT endpoint; a vendor IN control request
/// 0x01 answers the serial, any other IN request stalls.
inline constexpr std::uint16_t kMtiVid = 0x2639;
inline constexpr std::uint16_t kMtiPid = 0x0017;

/// A device a testbed emulates, seen from the device's side.
class EmulatedUsb {
 public:
  virtual ~EmulatedUsb() = default;
  /// Its sysfs name ("1-2") and libusb's "bus:address" ("001:002").
  virtual std::string bus_path() const = 0;
  virtual std::string path() const = 0;
  /// Queues transfers on the bulk IN endpoint, sent in order as the host
  /// reads them; returns at once.
  virtual void send_bulk_in(std::vector<Bytes> transfers) = 0;
  /// The next transfer the host writes to the bulk OUT endpoint (empty
  /// after a few seconds without one). Ask before the host writes.
  virtual std::future<Bytes> next_bulk_out() = 0;
  /// OUT control requests received: the 8-byte setup packet, then the data.
  virtual std::vector<Bytes> control_out() const = 0;
  /// A disconnect the host sees (and a hotplug departure).
  virtual void unplug() = 0;
  /// The same device (same serial) connects again; returns when the host
  /// can use it.
  virtual void replug() = 0;
};

class UsbTestbed : public TransportTestbed {
 public:
  /// Adds a device with this serial; it stays owned by the testbed.
  virtual EmulatedUsb& add(const std::string& serial) = 0;
  /// wMaxPacketSize of the bulk endpoints as the device describes them.
  virtual std::uint16_t bulk_max_packet() const = 0;
};

/// The cases of usb_transport_cases.cpp (see testbed_suite.hpp).
using UsbTier = Tier<UsbTestbed>;
class UsbTransport : public TestbedSuite<UsbTestbed> {};

}  // namespace demtrack::drivers::test_support
