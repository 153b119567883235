// The message shown when a device is present but its node cannot be
// opened for lack of permission: which node, which group the shipped udev
// rules (packaging/udev/70-demtrack.rules) grant it to, and what to do.
// The live source puts it in the device's status reason and logs it once
// per device, not on every back-off retry.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "drivers/device_info.hpp"

namespace demtrack::daemon {

/// The group packaging/udev/70-demtrack.rules (and packaging/sysusers)
/// give read/write access to the tracking hardware.
inline constexpr std::string_view kDeviceGroup = "demtrack";
/// The shipped rules file, relative to the source tree, and where it is installed.
inline constexpr std::string_view kUdevRulesFile = "packaging/udev/70-demtrack.rules";
inline constexpr std::string_view kUdevRulesInstalled = "/usr/lib/udev/rules.d/70-demtrack.rules";

/// The device node a backend opens: the hidraw path for HID,
/// /dev/bus/usb/BBB/AAA for a USB "bus:address", "" for CAN.
std::string device_node(const drivers::DeviceInfo& device);

/// USB vendor ids the shipped rules cover (5DT 0x5D70, Xsens 0x2639); a
/// test checks the rules file names each of them.
std::span<const std::uint16_t> udev_rule_vendors();

/// One line for the log and the status: the node (hidraw path,
/// /dev/bus/usb/BBB/AAA, or the CAN interface), the group and the fix:
/// `sudo usermod -aG demtrack $USER` and log in again, after installing
/// the rules when they are missing. For a vendor the shipped rules do not
/// cover, the udev line to add instead. `slot` names the configured device.
std::string permission_hint(const drivers::DeviceInfo& device, std::string_view slot = {});

}  // namespace demtrack::daemon
