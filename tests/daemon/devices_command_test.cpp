// `demtrack devices` on synthetic enumerations: the profile matching the
// runtime uses (daemon/station/profile_match.hpp), stable ids, the node probe and
// the permission hint.
#include <gtest/gtest.h>

#include <cerrno>
#include <sstream>

#include "daemon/cli/devices_command.hpp"
#include "daemon/config/config_profiles.hpp"
#include "daemon/station/permission_hint.hpp"
#include "daemon/station/profile_match.hpp"

namespace demtrack::daemon {
namespace {

drivers::DeviceInfo glove(std::uint16_t pid, std::string serial, std::string node) {
  drivers::DeviceInfo d;
  d.transport = Transport::hid;
  d.vendor_id = 0x5D70;
  d.product_id = pid;
  d.serial = std::move(serial);
  d.path = std::move(node);
  d.interface_number = 0;
  d.manufacturer = "5DT";
  d.product = "Data Glove Ultra";
  return d;
}

drivers::DeviceInfo xsens(std::uint16_t pid, std::string serial, std::string path) {
  drivers::DeviceInfo d;
  d.transport = Transport::usb;
  d.vendor_id = 0x2639;
  d.product_id = pid;
  d.serial = std::move(serial);
  d.path = std::move(path);
  d.bus_path = "1-2.3";
  return d;
}

const ProfileCatalog& builtin() {
  static const ProfileCatalog c = load_profile_catalog({builtin_profile_dir()});
  return c;
}

TEST(ProfileMatch, BuiltInProfilesLoad) {
  EXPECT_TRUE(builtin().errors.empty());
  EXPECT_NE(builtin().find("xsens-mti-usb"), nullptr);
  EXPECT_NE(builtin().find("5dt-ultra-14-right"), nullptr);
}

TEST(ProfileMatch, GlovesMatchByPidBitField) {
  // The 5DT PID bit field tells hand and sensor count apart (PROTOCOLS.md).
  EXPECT_EQ(matching_profiles(builtin(), glove(0x0000, "A1", "/dev/hidraw0")),
            std::vector<std::string>{"5dt-ultra-14-right"});
  EXPECT_EQ(matching_profiles(builtin(), glove(0x0013, "A1", "/dev/hidraw0")),
            std::vector<std::string>{"5dt-ultra-5-left"});
  EXPECT_TRUE(matching_profiles(builtin(), glove(0x0004, "A1", "/dev/hidraw0")).empty())
      << "PID 0x0004 is in no glove profile";
}

TEST(ProfileMatch, XsensByVidAndPidOnUsbOnly) {
  EXPECT_EQ(matching_profiles(builtin(), xsens(0x0003, "03880001", "001:004")),
            std::vector<std::string>{"xsens-mti-usb"});
  EXPECT_TRUE(matching_profiles(builtin(), xsens(0x0100, "X", "001:004")).empty());
  drivers::DeviceInfo as_hid = xsens(0x0003, "X", "/dev/hidraw1");
  as_hid.transport = Transport::hid;
  EXPECT_TRUE(matching_profiles(builtin(), as_hid).empty()) << "transport is part of the match";
}

TEST(ProfileMatch, HidSensorByUsageAndCanByInterface) {
  drivers::DeviceInfo sensor;
  sensor.transport = Transport::hid;
  sensor.vendor_id = 0x1234;
  sensor.usage_page = 0x0020;
  sensor.usage = 0x0001;
  sensor.path = "/dev/hidraw5";
  EXPECT_EQ(matching_profiles(builtin(), sensor), std::vector<std::string>{"hid-sensor-imu"});
  sensor.usage = 0x0073;
  EXPECT_TRUE(matching_profiles(builtin(), sensor).empty());

  drivers::DeviceInfo can;
  can.transport = Transport::can;
  can.path = "can0";
  EXPECT_EQ(matching_profiles(builtin(), can), std::vector<std::string>{"xsens-mti680-can"});
  can.path = "vcan0";
  EXPECT_TRUE(matching_profiles(builtin(), can).empty());
}

TEST(ProfileMatch, NarrowedMatchesFromTheConfiguration) {
  DeviceMatch m = builtin().find("xsens-mti-usb")->match;
  m.serial = "03880002";
  EXPECT_FALSE(acceptor_for(m)(xsens(0x0003, "03880001", "001:004")));
  EXPECT_TRUE(acceptor_for(m)(xsens(0x0003, "03880002", "001:005")));
  m.interface = 1;
  EXPECT_FALSE(acceptor_for(m)(xsens(0x0003, "03880002", "001:005")));
  DeviceMatch by_product;
  by_product.transport = Transport::hid;
  by_product.pids = {0x0006};
  by_product.product = "Ultra";
  EXPECT_TRUE(acceptor_for(by_product)(glove(0x0006, "", "/dev/hidraw2")));
  EXPECT_FALSE(acceptor_for(by_product)(glove(0x0002, "", "/dev/hidraw2")));
}

TEST(DevicesCommand, NodesOfEachTransport) {
  EXPECT_EQ(device_node(glove(0, "", "/dev/hidraw3")), "/dev/hidraw3");
  EXPECT_EQ(device_node(xsens(3, "", "1:4")), "/dev/bus/usb/001/004");
  EXPECT_EQ(device_node(xsens(3, "", "garbage")), "");
  drivers::DeviceInfo can;
  can.transport = Transport::can;
  can.path = "can0";
  EXPECT_EQ(device_node(can), "");
}

TEST(DevicesCommand, ListingShowsIdsProfilesAndPermissionHints) {
  drivers::DeviceInfo can;
  can.transport = Transport::can;
  can.path = "can0";
  std::vector<drivers::DeviceInfo> found = {xsens(0x0011, "03880001", "001:004"),
                                            glove(0x0002, "G-7", "/dev/hidraw3"), can};
  std::vector<std::string> probed;
  const auto listed = classify_devices(found, builtin(), [&](const std::string& node) {
    probed.push_back(node);
    return node == "/dev/hidraw3" ? EACCES : 0;
  });
  EXPECT_EQ(probed, (std::vector<std::string>{"/dev/hidraw3", "/dev/bus/usb/001/004"}));
  ASSERT_EQ(listed.size(), 3u);
  // Sorted by transport: hid, usb, can.
  EXPECT_EQ(listed[0].info.id, "hid:5d70:0002:sn=G-7:if0");
  EXPECT_EQ(listed[1].info.id, "usb:2639:0011:sn=03880001");
  EXPECT_EQ(listed[2].info.id, "can:if=can0");
  // The live source's text (its exact wording: permission_hint_test.cpp).
  EXPECT_EQ(listed[0].problem, permission_hint(listed[0].info));
  EXPECT_EQ(listed[0].problem->find("no permission to open /dev/hidraw3 ("), 0u);
  EXPECT_FALSE(listed[1].problem);

  std::ostringstream out;
  print_devices(listed, builtin(), DevicesOptions{}, out);
  EXPECT_EQ(out.str(),
            "hid  hid:5d70:0002:sn=G-7:if0\n"
            "    5d70:0002  5DT Data Glove Ultra\n"
            "    path /dev/hidraw3  interface 0\n"
            "    profile 5dt-ultra-14-right\n"
            "    ! " +
                permission_hint(listed[0].info) +
                "\n"
                "usb  usb:2639:0011:sn=03880001\n"
                "    2639:0011\n"
                "    path 001:004  port 1-2.3\n"
                "    profile xsens-mti-usb\n"
                "can  can:if=can0\n"
                "    path can0\n"
                "    profile xsens-mti680-can\n");
}

TEST(DevicesCommand, OtherOpenErrorsAreNamed) {
  const auto listed = classify_devices({glove(0, "", "/dev/hidraw9")}, builtin(),
                                       [](const std::string&) { return ENOENT; });
  ASSERT_EQ(listed.size(), 1u);
  EXPECT_EQ(listed[0].problem, "cannot open /dev/hidraw9: No such file or directory");
}

TEST(DevicesCommand, NoneFoundSaysWhatToCheckNext) {
  std::ostringstream out;
  DevicesOptions looked;
  looked.can = false;
  print_devices({}, builtin(), looked, out);
  const std::string text = out.str();
  EXPECT_TRUE(text.starts_with("no devices found on HID, USB (not looked at: CAN (--no-can))\n"))
      << text;
  // Cabling, permissions (udev rules and group), and every known device.
  EXPECT_NE(text.find("`lsusb`"), std::string::npos) << text;
  EXPECT_NE(text.find("/usr/lib/udev/rules.d/70-demtrack.rules"), std::string::npos) << text;
  EXPECT_NE(text.find("sudo usermod -aG demtrack $USER"), std::string::npos) << text;
  EXPECT_NE(text.find("5dt-ultra-14-right: 5DT Data Glove Ultra 14, right hand on HID"),
            std::string::npos)
      << text;
  for (const auto& p : builtin().profiles) {
    EXPECT_NE(text.find("      " + p.name + ": "), std::string::npos) << p.name;
  }
}

}  // namespace
}  // namespace demtrack::daemon
