#include "daemon/station/permission_hint.hpp"

#include <algorithm>
#include <array>
#include <cstdio>

namespace demtrack::daemon {

namespace {

// Keep in step with packaging/udev/70-demtrack.rules (checked by
// tests/daemon/permission_hint_test.cpp).
constexpr std::array<std::uint16_t, 2> kRuleVendors = {0x5D70, 0x2639};

std::string hex4(std::uint16_t v) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "%04x", v);
  return buf;
}

// The rule line a vendor the shipped file lacks needs, in the file's own form.
std::string rule_line(const drivers::DeviceInfo& d) {
  const std::string group = "GROUP=\"" + std::string(kDeviceGroup) + "\", MODE=\"0660\"";
  if (d.transport == Transport::usb) {
    return "SUBSYSTEM==\"usb\", ENV{DEVTYPE}==\"usb_device\", ATTR{idVendor}==\"" +
           hex4(d.vendor_id) + "\", ATTR{idProduct}==\"" + hex4(d.product_id) + "\", " + group +
           ", TAG+=\"uaccess\"";
  }
  return "SUBSYSTEM==\"hidraw\", ATTRS{idVendor}==\"" + hex4(d.vendor_id) +
         "\", ATTRS{idProduct}==\"" + hex4(d.product_id) + "\", " + group + ", TAG+=\"uaccess\"";
}

}  // namespace

std::string device_node(const drivers::DeviceInfo& d) {
  if (d.transport == Transport::hid) return d.path;
  if (d.transport == Transport::usb) {
    unsigned bus = 0, address = 0;
    char tail = 0;
    if (std::sscanf(d.path.c_str(), "%u:%u%c", &bus, &address, &tail) == 2) {
      char buf[64];
      std::snprintf(buf, sizeof buf, "/dev/bus/usb/%03u/%03u", bus, address);
      return buf;
    }
    return "";
  }
  return "";
}

std::span<const std::uint16_t> udev_rule_vendors() { return kRuleVendors; }

std::string permission_hint(const drivers::DeviceInfo& device, std::string_view slot) {
  std::string node = device_node(device);
  if (node.empty()) node = device.path.empty() ? device.id : device.path;
  std::string text = "no permission to open " + node;
  if (!slot.empty() || !device.id.empty()) {
    text += " (";
    if (!slot.empty()) text += "device '" + std::string(slot) + "'";
    if (!slot.empty() && !device.id.empty()) text += ", ";
    text += device.id + ")";
  }
  text += ": ";
  const std::string group(kDeviceGroup);
  const std::string usermod = "`sudo usermod -aG " + group + " $USER`, then log out and in again";
  if (device.transport == Transport::can) {
    // SocketCAN needs no device node; a refusal comes from the sandbox or
    // a capability (e.g. a service without AF_CAN).
    text += "the CAN socket was refused; allow AF_CAN for the daemon (packaging/systemd) or run " +
            usermod;
    return text;
  }
  const auto vendors = udev_rule_vendors();
  const bool covered = std::find(vendors.begin(), vendors.end(), device.vendor_id) != vendors.end();
  if (covered) {
    text += "the shipped udev rules give group '" + group + "' read/write access; run " + usermod +
            " (install " + std::string(kUdevRulesFile) + " as " + std::string(kUdevRulesInstalled) +
            " and run `sudo udevadm control --reload && sudo udevadm trigger` if it is missing)";
  } else {
    text += "the shipped udev rules do not cover vendor " + hex4(device.vendor_id) + "; add `" +
            rule_line(device) + "` to " + std::string(kUdevRulesInstalled) +
            ", run `sudo udevadm control --reload && sudo udevadm trigger`, then " + usermod;
  }
  return text;
}

}  // namespace demtrack::daemon
