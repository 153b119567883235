// Device profiles: every validation error names file, line, column and
// key, and says what is expected.
#include <gtest/gtest.h>

#include "devices/profiles/device_profile.hpp"

namespace demtrack {
namespace {

constexpr const char* kGood = R"(name = "t"
codec = "xbus"
[match]
transport = "usb"
vid = 0x2639
[xbus]
[[xbus.output]]
data = "quaternion"
rate_hz = 100
)";

TEST(ProfileValidation, MinimalProfileIsValid) {
  const auto r = parse_profile(kGood, "t.toml");
  ASSERT_TRUE(r.profile) << (r.errors.empty() ? "" : r.errors[0].to_string());
  EXPECT_EQ(r.profile->xbus->output.items[0].precision, xbus::Precision::float32);
}

struct Case {
  const char* text;
  int line;
  int column;
  const char* key;
  const char* message_part;
};

class ProfileErrors : public ::testing::TestWithParam<Case> {};

TEST_P(ProfileErrors, NamesFileLineKeyAndExpectation) {
  const Case c = GetParam();
  const auto r = parse_profile(c.text, "dir/bad.toml");
  ASSERT_FALSE(r.profile);
  ASSERT_FALSE(r.errors.empty());
  const ProfileError& e = r.errors[0];
  EXPECT_EQ(e.file, "dir/bad.toml");
  EXPECT_EQ(e.line, c.line) << e.to_string();
  EXPECT_EQ(e.column, c.column) << e.to_string();
  EXPECT_EQ(e.key, c.key) << e.to_string();
  EXPECT_NE(e.message.find(c.message_part), std::string::npos) << e.to_string();
  EXPECT_EQ(e.to_string().rfind("dir/bad.toml:" + std::to_string(c.line) + ":", 0), 0U);
}

// Shorthands for the common head of a valid xbus profile.
#define HEAD "name = \"t\"\ncodec = \"xbus\"\n[match]\ntransport = \"usb\"\nvid = 1\n"
#define OUT "[xbus]\n[[xbus.output]]\ndata = \"quaternion\"\nrate_hz = 100\n"

INSTANTIATE_TEST_SUITE_P(
    All, ProfileErrors,
    ::testing::Values(
        Case{"name = \n", 1, 8, "", "TOML syntax"},
        Case{"colour = 3\n" HEAD OUT, 1, 1, "colour", "unknown key; expected one of: name"},
        Case{HEAD "serial_no = \"x\"\n" OUT, 6, 1, "match.serial_no", "unknown key"},
        Case{"codec = \"xbus\"\n[match]\ntransport = \"usb\"\nvid = 1\n" OUT, 1, 1, "name",
             "missing; expected a string"},
        Case{"name = 5\ncodec = \"xbus\"\n[match]\ntransport = \"usb\"\nvid = 1\n" OUT, 1, 8,
             "name", "expected a string, found an integer"},
        Case{"name = \"t\"\ncodec = \"xbux\"\n[match]\ntransport = \"usb\"\nvid = 1\n", 2, 9,
             "codec", "'xbux' is not valid; expected one of: 5dt-ultra, hid-sensor, xbus, mti-can"},
        Case{"name = \"t\"\ncodec = \"xbus\"\n" OUT, 1, 1, "match",
             "missing; expected a [match] table"},
        Case{"name = \"t\"\ncodec = \"xbus\"\n[match]\ntransport = \"usb\"\nvid = 0x12345\n" OUT, 5,
             7, "match.vid", "expected an integer 0..65535 (0xffff), found 74565"},
        Case{"name = \"t\"\ncodec = \"xbus\"\n[match]\ntransport = \"usb\"\nvid = 1\npid = [1, "
             "\"a\"]\n" OUT,
             6, 11, "match.pid[1]", "found a string"},
        Case{"name = \"t\"\ncodec = \"xbus\"\n[match]\ntransport = \"serial\"\nvid = 1\n" OUT, 4,
             13, "match.transport", "expected one of: hid, usb, can"},
        Case{"name = \"t\"\ncodec = \"xbus\"\n[match]\ntransport = \"usb\"\n" OUT, 3, 1,
             "match.vid", "needs vid"},
        Case{HEAD "usage_page = 32\n" OUT, 6, 14, "match.usage_page",
             "only valid with transport \"hid\""},
        Case{HEAD "can_interface = \"can0\"\n" OUT, 6, 17, "match.can_interface",
             "only valid with transport \"can\""},
        Case{"name = \"t\"\ncodec = \"mti-can\"\n[match]\ntransport = \"can\"\n[mti_can]\ndbc = "
             "\"x.dbc\"\n",
             3, 1, "match.can_interface", "needs the SocketCAN interface"},
        Case{"name = \"t\"\ncodec = \"mti-can\"\n[match]\ntransport = \"can\"\ncan_interface = "
             "\"can0\"\ncan_id = 0x800\n"
             "[mti_can]\ndbc = \"x.dbc\"\n",
             6, 10, "match.can_id", "expected an integer 0..2047 (0x7ff), found 2048"},
        Case{"name = \"t\"\ncodec = \"mti-can\"\n[match]\ntransport = \"can\"\ncan_interface = "
             "\"can0\"\ncan_id = 0x10\n"
             "can_mask = 0x700\n[mti_can]\ndbc = \"x.dbc\"\n",
             6, 10, "match.can_id", "bits outside can_mask"},
        Case{HEAD, 1, 1, "xbus", "missing; codec \"xbus\" needs a [xbus] table"},
        Case{HEAD OUT "[glove_5dt]\nhand = \"left\"\nsensors = 5\n", 10, 1, "glove_5dt",
             "only valid with codec = \"5dt-ultra\""},
        Case{HEAD "[xbus]\n[[xbus.output]]\ndata = \"quaternions\"\nrate_hz = 1\n", 8, 8,
             "xbus.output[0].data", "'quaternions' is not valid"},
        Case{HEAD "[xbus]\n[[xbus.output]]\ndata = \"packet_counter\"\nprecision = "
                  "\"float64\"\nrate_hz = 1\n",
             9, 13, "xbus.output[0].precision", "only valid for floating-point data"},
        Case{HEAD
             "[xbus]\n[[xbus.output]]\ndata = \"rate_of_turn\"\nframe = \"ned\"\nrate_hz = 1\n",
             9, 9, "xbus.output[0].frame", "only valid for earth-frame data"},
        Case{HEAD "[xbus]\n[[xbus.output]]\ndata = \"euler\"\nprecision = \"fp24\"\nrate_hz = 1\n",
             9, 13, "xbus.output[0].precision",
             "expected one of: float32, fp1220, fp1632, float64"},
        Case{HEAD "[xbus]\n[[xbus.output]]\ndata = \"euler\"\n", 7, 1, "xbus.output[0].rate_hz",
             "missing"},
        Case{HEAD "[xbus]\n[[xbus.output]]\ndata = \"euler\"\nrate_hz = 70000\n", 9, 11,
             "xbus.output[0].rate_hz", "expected an integer 0..65535, found 70000"},
        Case{HEAD "[xbus]\noutput = []\n", 7, 10, "xbus.output", "non-empty array"},
        Case{HEAD "[xbus]\noutput = 5\n", 7, 10, "xbus.output",
             "expected an array of tables ([[xbus.output]]), found an integer"},
        Case{HEAD "[xbus]\noutput = [1]\n", 7, 11, "xbus.output[0]",
             "expected a table, found an integer"},
        Case{HEAD OUT "[[xbus.output]]\ndata = \"quaternion\"\nrate_hz = 1\n", 10, 1,
             "xbus.output[1].data", "listed twice"},
        Case{HEAD OUT "[[imu]]\nsegment = \"tail\"\n", 11, 11, "imu[0].segment",
             "'tail' is not valid; expected one of: pelvis"},
        Case{HEAD OUT "[[imu]]\nsegment = \"head\"\naxes = \"x=y, y=x, z=z\"\n", 12, 8,
             "imu[0].axes", "reflection"},
        Case{HEAD OUT "[[imu]]\nsegment = \"head\"\nsensor = 300\n", 12, 10, "imu[0].sensor",
             "expected an integer 0..255"},
        Case{HEAD OUT "[[imu]]\nsegment = \"head\"\n[[imu]]\nsegment = \"chest\"\n", 12, 1,
             "imu[1].sensor", "mapped twice"},
        Case{"imu = 3\n" HEAD OUT, 1, 7, "imu", "expected an array of tables"},
        Case{HEAD OUT "[[glove]]\nsensor = \"index_near\"\njoint = \"index_proximal\"\n", 10, 1,
             "glove", "has no glove sensors"},
        Case{"name = \"g\"\ncodec = \"5dt-ultra\"\n[match]\ntransport = \"hid\"\nvid = "
             "1\n[glove_5dt]\nhand = \"left\"\n"
             "sensors = 7\n",
             8, 11, "glove_5dt.sensors", "expected 5 or 14"},
        Case{"name = \"g\"\ncodec = \"5dt-ultra\"\n[match]\ntransport = \"hid\"\nvid = "
             "1\n[glove_5dt]\nhand = \"up\"\n"
             "sensors = 5\n",
             7, 8, "glove_5dt.hand", "expected one of: left, right"},
        Case{"name = \"g\"\ncodec = \"5dt-ultra\"\n[match]\ntransport = \"hid\"\nvid = "
             "1\n[glove_5dt]\nhand = \"left\"\n"
             "sensors = 5\n[[glove]]\nsensor = \"index_far\"\njoint = \"index_intermediate\"\n",
             10, 10, "glove[0].sensor", "does not exist on a 5-sensor glove"},
        Case{"name = \"g\"\ncodec = \"5dt-ultra\"\n[match]\ntransport = \"hid\"\nvid = "
             "1\n[glove_5dt]\nhand = \"left\"\n"
             "sensors = 14\n[[glove]]\nsensor = \"index_far\"\njoint = \"index_knuckle\"\n",
             11, 9, "glove[0].joint", "'index_knuckle' is not valid"},
        Case{"name = \"g\"\ncodec = \"5dt-ultra\"\n[match]\ntransport = \"hid\"\nvid = "
             "1\n[glove_5dt]\nhand = \"left\"\n"
             "sensors = 14\n[[glove]]\nsensor = \"index_far\"\njoint = \"index_distal\"\nmotion = "
             "\"twist\"\n",
             12, 10, "glove[0].motion", "expected one of: flexion, abduction"},
        Case{"name = \"t\"\ncodec = \"mti-can\"\n[match]\ntransport = \"can\"\ncan_interface = "
             "\"can0\"\n[mti_can]\n"
             "dbc = \"x.dbc\"\ngroup = [\"SampleTime\", \"Nope\"]\n",
             8, 24, "mti_can.group[1]", "'Nope' is not valid; expected one of: Error"},
        Case{"name = \"t\"\ncodec = \"mti-can\"\n[match]\ntransport = \"can\"\ncan_interface = "
             "\"can0\"\n[mti_can]\n"
             "dbc = \"x.dbc\"\ngroup = \"SampleTime\"\n",
             8, 9, "mti_can.group", "expected an array of strings, found a string"},
        Case{"name = \"t\"\ncodec = \"mti-can\"\n[match]\ntransport = \"can\"\ncan_interface = "
             "\"can0\"\n[mti_can]\n"
             "group = []\n",
             6, 1, "mti_can.dbc", "missing; expected a string"}));

TEST(ProfileValidation, ReportsAllErrorsInLineOrder) {
  const auto r = parse_profile("name = 1\ncodec = \"nope\"\nextra = true\n", "x.toml");
  ASSERT_GE(r.errors.size(), 4U);  // name type, codec value, unknown key, missing match
  for (std::size_t i = 1; i < r.errors.size(); ++i) {
    EXPECT_LE(r.errors[i - 1].line, r.errors[i].line);
  }
}

TEST(ProfileValidation, ChannelErrorsKeepTheFilesIndices) {
  // imu[0] is not a table; imu[1]'s error must still say imu[1].
  const auto r = parse_profile("imu = [3, {segment = \"tail\"}]\n" HEAD OUT, "x.toml");
  ASSERT_EQ(r.errors.size(), 2U);
  EXPECT_EQ(r.errors[0].to_string(),
            "x.toml:1:8: key 'imu[0]': expected a table, found an integer");
  EXPECT_EQ(r.errors[1].key, "imu[1].segment") << r.errors[1].to_string();
}

TEST(ProfileValidation, RelativeDbcPathResolvesAgainstTheProfile) {
  const auto r = parse_profile(
      "name = \"t\"\ncodec = \"mti-can\"\n[match]\ntransport = \"can\"\ncan_interface = \"can0\"\n"
      "[mti_can]\ndbc = \"../dbc/a.dbc\"\n",
      "/etc/demtrack/profiles/t.toml");
  ASSERT_TRUE(r.profile);
  EXPECT_EQ(r.profile->mti_can->dbc, "/etc/demtrack/dbc/a.dbc");
}

}  // namespace
}  // namespace demtrack
