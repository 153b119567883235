// Device profiles: every shipped profile loads and says what it should;
// axis maps; the folder loader.
#include <gtest/gtest.h>

#include <filesystem>

#include "devices/dbc/dbc_parser.hpp"
#include "devices/profiles/device_profile.hpp"
#include "tests/source_root.hpp"

namespace demtrack {
namespace {

const std::string kRoot = demtrack::test::source_root();
const std::string kProfiles = kRoot + "/devices/profiles";

std::string errors_of(const ProfileLoadResult& r) {
  std::string s;
  for (const auto& e : r.errors) s += e.to_string() + "\n";
  return s;
}

TEST(ProfileLoader, EveryShippedProfileLoads) {
  const auto all = load_profile_directory(kProfiles);
  std::vector<std::string> names;
  for (const auto& r : all) {
    ASSERT_TRUE(r.profile) << errors_of(r);
    names.push_back(r.profile->name);
    EXPECT_EQ(std::filesystem::path(r.profile->file).stem().string(), r.profile->name);
  }
  EXPECT_EQ(names,
            (std::vector<std::string>{"5dt-ultra-14-left", "5dt-ultra-14-right", "5dt-ultra-5-left",
                                      "5dt-ultra-5-right", "hid-sensor-imu", "xsens-mti-usb",
                                      "xsens-mti680-can"}));
}

TEST(ProfileLoader, XsensUsbProfile) {
  const auto r = load_profile(kProfiles + "/xsens-mti-usb.toml");
  ASSERT_TRUE(r.profile) << errors_of(r);
  const DeviceProfile& p = *r.profile;
  EXPECT_EQ(p.codec, "xbus");
  EXPECT_EQ(p.match.transport, Transport::usb);
  EXPECT_EQ(p.match.vid, 0x2639);
  EXPECT_EQ(p.match.pids.size(), 7U);
  EXPECT_EQ(p.match.pids.back(), 0x0017);
  ASSERT_TRUE(p.xbus);
  ASSERT_EQ(p.xbus->output.items.size(), 8U);
  // The strapdown increment beside the rate (the filter integrates it).
  EXPECT_EQ(p.xbus->output.items[4].type, xbus::DataType::delta_q);
  EXPECT_EQ(p.xbus->output.items[4].data_id(), 0x8030);
  EXPECT_EQ(p.xbus->output.items[2].type, xbus::DataType::quaternion);
  EXPECT_EQ(p.xbus->output.items[2].data_id(), 0x2010);
  EXPECT_EQ(p.xbus->output.items[2].rate_hz, 100);
  EXPECT_EQ(p.xbus->output.items[0].rate_hz, 0xFFFF);
  ASSERT_EQ(p.imus.size(), 1U);
  EXPECT_EQ(p.imus[0].segment, "right_forearm");
  EXPECT_TRUE(p.imus[0].axes.matrix().isIdentity());
}

TEST(ProfileLoader, MtiCanProfileResolvesItsDbc) {
  const auto r = load_profile(kProfiles + "/xsens-mti680-can.toml");
  ASSERT_TRUE(r.profile) << errors_of(r);
  const DeviceProfile& p = *r.profile;
  EXPECT_EQ(p.match.transport, Transport::can);
  EXPECT_EQ(p.match.can_interface, "can0");
  EXPECT_EQ(p.match.can_mask, 0x780U);
  ASSERT_TRUE(p.mti_can);
  EXPECT_EQ(p.mti_can->group.size(), 6U);
  EXPECT_EQ(p.mti_can->group[3], MtiCanMessage::quaternion);
  const auto db = dbc::parse_file(p.mti_can->dbc);
  EXPECT_TRUE(db.database) << db.error->to_string();
  const Eigen::Matrix3d m = p.imus[0].axes.matrix();
  EXPECT_EQ(m * Eigen::Vector3d(1, 2, 3), Eigen::Vector3d(-1, -2, 3));
}

TEST(ProfileLoader, GloveProfiles) {
  const auto five = load_profile(kProfiles + "/5dt-ultra-5-left.toml");
  ASSERT_TRUE(five.profile) << errors_of(five);
  EXPECT_EQ(five.profile->glove_5dt->hand, Hand::left);
  EXPECT_EQ(five.profile->glove_5dt->sensors, 5);
  EXPECT_EQ(five.profile->match.pids, (std::vector<std::uint16_t>{0x11, 0x13, 0x17}));
  EXPECT_EQ(five.profile->gloves.size(), 5U);
  const auto fourteen = load_profile(kProfiles + "/5dt-ultra-14-right.toml");
  ASSERT_TRUE(fourteen.profile) << errors_of(fourteen);
  ASSERT_EQ(fourteen.profile->gloves.size(), 14U);
  EXPECT_EQ(fourteen.profile->gloves[2].sensor, GloveSensor::thumb_index);
  EXPECT_EQ(fourteen.profile->gloves[2].motion, GloveMotion::abduction);
  EXPECT_EQ(fourteen.profile->match.pids[0], 0x0000);
  // Every 5DT PID's bit 0 says the hand (PROTOCOLS.md §1).
  for (const auto& f :
       {"5dt-ultra-5-left", "5dt-ultra-5-right", "5dt-ultra-14-left", "5dt-ultra-14-right"}) {
    const auto r = load_profile(kProfiles + "/" + f + ".toml");
    ASSERT_TRUE(r.profile);
    for (const auto pid : r.profile->match.pids) {
      EXPECT_EQ((pid & 1) != 0, r.profile->glove_5dt->hand == Hand::left) << f;
      EXPECT_EQ((pid & 0x10) != 0, r.profile->glove_5dt->sensors == 5) << f;
    }
  }
}

TEST(ProfileLoader, AxisMapParsing) {
  std::string why;
  const auto m = AxisMap::parse("x=-y, y=x, z=z", why);
  ASSERT_TRUE(m) << why;
  EXPECT_EQ(m->matrix() * Eigen::Vector3d(1, 2, 3), Eigen::Vector3d(-2, 1, 3));
  EXPECT_DOUBLE_EQ(m->matrix().determinant(), 1.0);
  EXPECT_TRUE(AxisMap::parse("z=+x,x=y,y=z", why));
  EXPECT_FALSE(AxisMap::parse("x=y, y=x, z=z", why));
  EXPECT_NE(why.find("reflection"), std::string::npos);
  EXPECT_FALSE(AxisMap::parse("x=x, y=x, z=z", why));
  EXPECT_NE(why.find("twice"), std::string::npos);
  EXPECT_FALSE(AxisMap::parse("x=x, y=y", why));
  EXPECT_NE(why.find("assign 2 axes"), std::string::npos);
  EXPECT_FALSE(AxisMap::parse("x=w, y=y, z=z", why));
  EXPECT_NE(why.find("'x=w'"), std::string::npos);
}

TEST(ProfileLoader, MissingFileAndFolder) {
  const auto r = load_profile("/nonexistent/p.toml");
  ASSERT_EQ(r.errors.size(), 1U);
  EXPECT_EQ(r.errors[0].to_string(), "/nonexistent/p.toml:0:0: cannot open file");
  const auto d = load_profile_directory("/nonexistent");
  ASSERT_EQ(d.size(), 1U);
  EXPECT_FALSE(d[0].profile);
}

}  // namespace
}  // namespace demtrack
