// The permission hint: names the node, the group the shipped udev rules
// grant and the fix; the vendors it calls covered are those in
// packaging/udev/70-demtrack.rules.
#include "daemon/station/permission_hint.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "tests/source_root.hpp"

namespace demtrack::daemon {
namespace {

drivers::DeviceInfo device(Transport t, std::uint16_t vid, std::uint16_t pid, std::string path) {
  drivers::DeviceInfo d;
  d.transport = t;
  d.vendor_id = vid;
  d.product_id = pid;
  d.path = std::move(path);
  d.serial = "A1";
  drivers::make_device_id(d);
  return d;
}

TEST(PermissionHint, CoveredHidDeviceNamesNodeGroupAndFix) {
  const auto d = device(Transport::hid, 0x5D70, 0x0011, "/dev/hidraw3");
  const std::string h = permission_hint(d, "left_glove");
  EXPECT_EQ(h.find("no permission to open /dev/hidraw3 (device 'left_glove', hid:5d70:0011:sn=A1)"),
            0u)
      << h;
  EXPECT_NE(h.find("group 'demtrack'"), std::string::npos) << h;
  EXPECT_NE(h.find("`sudo usermod -aG demtrack $USER`, then log out and in again"),
            std::string::npos)
      << h;
  EXPECT_NE(h.find("packaging/udev/70-demtrack.rules"), std::string::npos) << h;
  EXPECT_NE(h.find("/usr/lib/udev/rules.d/70-demtrack.rules"), std::string::npos) << h;
  EXPECT_EQ(h.find('\n'), std::string::npos);  // one line for log and status
}

TEST(PermissionHint, UsbDeviceNamesItsUsbfsNode) {
  const auto d = device(Transport::usb, 0x2639, 0x0003, "001:004");
  const std::string h = permission_hint(d);
  EXPECT_EQ(h.find("no permission to open /dev/bus/usb/001/004 (usb:2639:0003:sn=A1)"), 0u) << h;
  EXPECT_NE(h.find("group 'demtrack'"), std::string::npos) << h;
}

TEST(PermissionHint, UncoveredVendorGetsTheRuleToAdd) {
  const auto d = device(Transport::hid, 0x1234, 0x5678, "/dev/hidraw9");
  const std::string h = permission_hint(d, "chest_imu");
  EXPECT_NE(h.find("do not cover vendor 1234"), std::string::npos) << h;
  EXPECT_NE(h.find("SUBSYSTEM==\"hidraw\", ATTRS{idVendor}==\"1234\", ATTRS{idProduct}==\"5678\", "
                   "GROUP=\"demtrack\", MODE=\"0660\", TAG+=\"uaccess\""),
            std::string::npos)
      << h;
  EXPECT_NE(h.find("sudo usermod -aG demtrack $USER"), std::string::npos) << h;
  const auto u = device(Transport::usb, 0x1234, 0x5678, "002:007");
  const std::string hu = permission_hint(u);
  EXPECT_NE(hu.find("SUBSYSTEM==\"usb\", ENV{DEVTYPE}==\"usb_device\", ATTR{idVendor}==\"1234\""),
            std::string::npos)
      << hu;
}

TEST(PermissionHint, CanSocketRefusal) {
  drivers::DeviceInfo d;
  d.transport = Transport::can;
  d.path = "can0";
  drivers::make_device_id(d);
  const std::string h = permission_hint(d, "imu");
  EXPECT_EQ(h.find("no permission to open can0"), 0u) << h;
  EXPECT_NE(h.find("AF_CAN"), std::string::npos) << h;
}

TEST(PermissionHint, CoveredVendorsAreTheShippedRulesOnes) {
  // The source tree this build was configured from.
  const auto root = std::filesystem::path(demtrack::test::source_root());
  std::ifstream in(root / std::string(kUdevRulesFile));
  ASSERT_TRUE(in) << kUdevRulesFile;
  std::stringstream s;
  s << in.rdbuf();
  const std::string rules = s.str();
  ASSERT_FALSE(udev_rule_vendors().empty());
  for (const auto vid : udev_rule_vendors()) {
    char hex[8];
    std::snprintf(hex, sizeof hex, "%04x", vid);
    const std::string granted = "ATTRS{idVendor}==\"" + std::string(hex) + "\", GROUP=\"" +
                                std::string(kDeviceGroup) + "\"";
    EXPECT_NE(rules.find(granted), std::string::npos) << granted;
  }
}

}  // namespace
}  // namespace demtrack::daemon
