// demtrackd's configuration loader: the shipped files load, every value
// lands in DaemonConfig, and broken files give exact, positioned errors.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "daemon/config/config_loader.hpp"
#include "tests/source_root.hpp"

namespace demtrack::daemon {
namespace {

// The source tree, from this file's path (as the devices tests find their profiles).
const std::string kConfigDir = demtrack::test::source_root() + "/daemon/config/";

std::vector<std::string> messages(const ConfigLoadResult& r) {
  std::vector<std::string> out;
  for (const auto& e : r.errors) out.push_back(e.to_string());
  return out;
}

TEST(ConfigLoader, DefaultFileIsTheDocumentedDefault) {
  const auto r = load_config(kConfigDir + "demtrackd.toml");
  ASSERT_TRUE(r.config) << ::testing::PrintToString(messages(r));
  const DaemonConfig& c = *r.config;
  EXPECT_EQ(c.source, SourceKind::simulated);
  EXPECT_TRUE(c.simulation.auto_calibrate);
  EXPECT_TRUE(c.simulation.trainee.devices.empty()) << "standard station";
  EXPECT_EQ(c.simulation.trainee.seed, 1u);
  EXPECT_DOUBLE_EQ(c.fusion.output_rate_hz, 100);
  EXPECT_EQ(c.fusion.degrade.hold_ns, 250'000'000);
  EXPECT_EQ(c.fusion.degrade.decay_ns, 1'000'000'000);
  ASSERT_EQ(c.vmc.size(), 1u);
  EXPECT_EQ(c.vmc[0].mode, VmcOptions::Mode::performer);
  EXPECT_EQ(c.vmc[0].address, "127.0.0.1");
  EXPECT_EQ(c.vmc[0].port, 39539);
  EXPECT_TRUE(c.status.terminal);
  EXPECT_FALSE(c.recording.enabled);
}

TEST(ConfigLoader, LiveExampleResolvesProfilesAndNarrowsMatches) {
  const auto r = load_config(kConfigDir + "example-live.toml");
  ASSERT_TRUE(r.config) << ::testing::PrintToString(messages(r));
  const DaemonConfig& c = *r.config;
  EXPECT_EQ(c.source, SourceKind::live);
  ASSERT_EQ(c.devices.size(), 8u);
  EXPECT_EQ(c.devices[0].slot, "left_glove");
  EXPECT_EQ(c.devices[0].match.transport, Transport::hid);
  EXPECT_EQ(c.devices[0].match.vid, 0x5D70);
  EXPECT_FALSE(c.devices[0].segment);
  const LiveDeviceConfig& imu = c.devices[7];
  EXPECT_EQ(imu.slot, "right_hand_imu");
  EXPECT_EQ(imu.profile, "xsens-mti-usb");
  EXPECT_EQ(imu.match.vid, 0x2639);
  EXPECT_EQ(imu.match.serial, "03880006");
  EXPECT_EQ(imu.segment, "right_hand");
  // Relative paths are anchored at the config file's folder (the
  // trailing "/" kept: it makes the path a folder).
  EXPECT_EQ(c.recording.path, kConfigDir + "recordings/");
  EXPECT_EQ(c.user.calibration_file, kConfigDir + "trainee-1.calibration.toml");
  EXPECT_DOUBLE_EQ(c.user.body.height, 1.80);
  EXPECT_DOUBLE_EQ(c.simulation.trainee.body.height, 1.80);
}

TEST(ConfigLoader, ReplayExample) {
  const auto r = load_config(kConfigDir + "example-replay.toml");
  ASSERT_TRUE(r.config) << ::testing::PrintToString(messages(r));
  EXPECT_EQ(r.config->source, SourceKind::replay);
  EXPECT_EQ(r.config->replay.file, kConfigDir + "recordings/session.mcap");
  EXPECT_TRUE(r.config->replay.loop);
  ASSERT_EQ(r.config->dem_streams.size(), 1u);
  EXPECT_EQ(r.config->dem_streams[0].port, 39600);
}

TEST(ConfigLoader, EmptyFileGivesDefaults) {
  const auto r = parse_config("", "empty.toml");
  ASSERT_TRUE(r.config);
  EXPECT_EQ(r.config->source, SourceKind::simulated);
  EXPECT_TRUE(r.config->vmc.empty());
}

TEST(ConfigLoader, CustomSimulationDevices) {
  const auto r = parse_config(R"(
[simulation]
seed = 7
session_s = 12.5
auto_calibrate = false
[[simulation.device]]
slot = "rg"
kind = "glove_5dt_5"
hand = "left"
[[simulation.device]]
slot = "can_imu"
kind = "xsens_can"
segment = "left_forearm"
can_base_id = 16
rate_hz = 50
mount_error = 0
)",
                              "sim.toml");
  ASSERT_TRUE(r.config) << ::testing::PrintToString(messages(r));
  const auto& t = r.config->simulation.trainee;
  EXPECT_EQ(t.seed, 7u);
  EXPECT_DOUBLE_EQ(t.session_s, 12.5);
  EXPECT_FALSE(r.config->simulation.auto_calibrate);
  ASSERT_EQ(t.devices.size(), 2u);
  EXPECT_EQ(t.devices[0].kind, sim::SimDeviceKind::glove_5dt_5);
  EXPECT_EQ(t.devices[0].hand, Hand::left);
  EXPECT_EQ(t.devices[1].kind, sim::SimDeviceKind::xsens_can);
  EXPECT_EQ(t.devices[1].segment, "left_forearm");
  EXPECT_EQ(t.devices[1].can_base_id, 16);
  EXPECT_EQ(t.devices[1].rate_hz, 50.0);
  EXPECT_EQ(t.devices[1].mount_error, 0.0);
}

TEST(ConfigLoader, AddressesAcceptLiteralsAndLocalhost) {
  EXPECT_TRUE(is_valid_address("127.0.0.1"));
  EXPECT_TRUE(is_valid_address("::1"));
  EXPECT_TRUE(is_valid_address("fe80::1"));
  EXPECT_TRUE(is_valid_address("localhost"));
  EXPECT_FALSE(is_valid_address("127.0.0.256"));
  EXPECT_FALSE(is_valid_address("example.com"));
  EXPECT_FALSE(is_valid_address(""));
}

TEST(ConfigLoader, VmcAssistantDefaultsToItsPort) {
  const auto r = parse_config("[[output.vmc]]\nmode = \"assistant\"\n", "a.toml");
  ASSERT_TRUE(r.config);
  EXPECT_EQ(r.config->vmc.at(0).port, 39540);
}

TEST(ConfigLoader, OutputMaxAgeDefaultsTo100MsAndZeroTurnsItOff) {
  const auto def = parse_config("", "a.toml");
  ASSERT_TRUE(def.config);
  EXPECT_EQ(def.config->output_max_age_ns, 100'000'000);
  const auto set = parse_config("[output]\nmax_age_ms = 250\n", "a.toml");
  ASSERT_TRUE(set.config);
  EXPECT_EQ(set.config->output_max_age_ns, 250'000'000);
  const auto off = parse_config("[output]\nmax_age_ms = 0\n", "a.toml");
  ASSERT_TRUE(off.config);
  EXPECT_EQ(off.config->output_max_age_ns, 0);
  const auto bad = parse_config("[output]\nmax_age_ms = -1\n", "a.toml");
  EXPECT_EQ(messages(bad), std::vector<std::string>{"a.toml:2:14: key 'output.max_age_ms': "
                                                    "expected a number 0..60000, found -1"});
}

TEST(ConfigLoader, MissingFileIsAnError) {
  const auto r = load_config("/nonexistent/demtrackd.toml");
  EXPECT_FALSE(r.config);
  EXPECT_EQ(messages(r),
            std::vector<std::string>{"/nonexistent/demtrackd.toml:0:0: cannot open file"});
}

struct Broken {
  const char* name;
  const char* text;
  std::vector<std::string> errors;
};

class ConfigErrors : public ::testing::TestWithParam<Broken> {};

TEST_P(ConfigErrors, ExactMessages) {
  const auto r = parse_config(GetParam().text, "c.toml");
  EXPECT_FALSE(r.config);
  EXPECT_EQ(messages(r), GetParam().errors);
}

const Broken kBroken[] = {
    {"syntax",
     "[source\nkind = 1\n",
     {"c.toml:1:8: TOML syntax: Error while parsing table header: expected ']', saw '\\n'"}},
    {"unknown_top_level_key",
     "\n\nsorce = 1\n",
     {"c.toml:3:1: key 'sorce': unknown key; expected one of: source, simulation, device, replay, "
      "user, fusion, output, recording, status, view"}},
    {"unknown_kind",
     "[source]\nkind = \"usb\"\n",
     {"c.toml:2:8: key 'source.kind': 'usb' is not valid; expected one of: simulated, live, "
      "replay"}},
    {"wrong_type",
     "[fusion]\noutput_rate_hz = \"fast\"\n",
     {"c.toml:2:18: key 'fusion.output_rate_hz': expected a number 1..1000, found a string"}},
    {"out_of_range_rate",
     "[fusion]\noutput_rate_hz = 1001\n",
     {"c.toml:2:18: key 'fusion.output_rate_hz': expected a number 1..1000, found 1001"}},
    {"nan_rate",
     "[fusion]\nhold_ms = nan\n",
     {"c.toml:2:11: key 'fusion.hold_ms': expected a number 0..60000, found nan"}},
    {"all_errors_collected",
     "[fusion]\njoint_limits = 1\ndecay_ms = -5\nextra = true\n",
     {"c.toml:2:16: key 'fusion.joint_limits': expected true or false, found an integer",
      "c.toml:3:12: key 'fusion.decay_ms': expected a number 0..60000, found -5",
      "c.toml:4:1: key 'fusion.extra': unknown key; expected one of: output_rate_hz, "
      "output_delay_ms, hold_ms, decay_ms, joint_limits, joint_heading"}},
    {"live_without_devices",
     "[source]\nkind = \"live\"\n",
     {"c.toml:0:0: key 'device': missing; source kind \"live\" needs at least one [[device]]"}},
    {"duplicate_device_name",
     "[source]\nkind = \"live\"\n[[device]]\nname = \"g\"\nprofile = \"5dt-ultra-14-left\"\n"
     "[[device]]\nname = \"g\"\nprofile = \"5dt-ultra-14-right\"\n",
     {"c.toml:7:8: key 'device[1].name': device name 'g' used twice"}},
    {"unknown_profile",
     "[[device]]\nname = \"x\"\nprofile = \"nope\"\n",
     {"c.toml:3:11: key 'device[0].profile': profile 'nope' not found; known: 5dt-ultra-14-left, "
      "5dt-ultra-14-right, 5dt-ultra-5-left, 5dt-ultra-5-right, hid-sensor-imu, xsens-mti-usb, "
      "xsens-mti680-can"}},
    {"device_missing_keys",
     "[[device]]\nserial = \"A\"\n",
     {"c.toml:1:1: key 'device[0].name': missing; expected a string",
      "c.toml:1:1: key 'device[0].profile': missing; expected a string"}},
    {"segment_on_glove",
     "[[device]]\nname = \"g\"\nprofile = \"5dt-ultra-14-left\"\nsegment = \"left_hand\"\n",
     {"c.toml:4:11: key 'device[0].segment': profile '5dt-ultra-14-left' has no IMU to place; "
      "segment is for IMU profiles"}},
    {"bad_segment",
     "[[device]]\nname = \"i\"\nprofile = \"xsens-mti-usb\"\nsegment = \"tail\"\n",
     {"c.toml:4:11: key 'device[0].segment': 'tail' is not valid; expected one of: pelvis, spine, "
      "chest, head, left_shoulder, left_upper_arm, left_forearm, left_hand, right_shoulder, "
      "right_upper_arm, right_forearm, right_hand"}},
    {"can_key_on_usb_profile",
     "[[device]]\nname = \"i\"\nprofile = \"xsens-mti-usb\"\ncan_interface = \"can0\"\n",
     {"c.toml:4:17: key 'device[0].can_interface': not valid for profile 'xsens-mti-usb' (only "
      "CAN profiles have a can_interface)"}},
    {"bad_address",
     "[[output.vmc]]\naddress = \"my-pc\"\n",
     {"c.toml:2:11: key 'output.vmc[0].address': 'my-pc' is not an IPv4 or IPv6 address (or "
      "\"localhost\")"}},
    {"port_range",
     "[[output.vmc]]\nport = 70000\n",
     {"c.toml:2:8: key 'output.vmc[0].port': expected an integer 1..65535, found 70000"}},
    {"bad_mode",
     "[[output.vmc]]\nmode = \"viewer\"\n",
     {"c.toml:2:8: key 'output.vmc[0].mode': 'viewer' is not valid; expected one of: performer, "
      "assistant"}},
    {"two_outputs_one_port",
     "[[output.vmc]]\nport = 39600\n[[output.dem_stream]]\naddress = \"localhost\"\n",
     {"c.toml:3:1: key 'output.dem_stream[0].port': localhost:39600 is already used by "
      "output.vmc[0]"}},
    {"unix_path_with_port",
     "[[output.dem_stream]]\nunix_path = \"/run/x\"\nport = 1\n",
     {"c.toml:3:8: key 'output.dem_stream[0].port': not valid together with unix_path (the "
      "stream goes to one of them)"}},
    {"dds_duplicate_station",
     "[[output.dds]]\ndomain = 3\n[[output.dds]]\ndomain = 3\n",
     {"c.toml:3:1: key 'output.dds[1].station': station 'station_1' in domain 3 is already "
      "published by output.dds[0]"}},
    {"dds_bad_station",
     "[[output.dds]]\nstation = \"a b\"\n",
     {"c.toml:2:11: key 'output.dds[0].station': 'a b' is not a valid station name: it is a "
      "ROS 2 name token in the DDS topics rt/<station>/joint_states and the tf frames "
      "<station>/<joint>, which takes a letter first, then letters, digits and '_' only, never "
      "two '_' in a row (e.g. 'a_b')"}},
    {"dds_station_leading_digit",
     "[[output.dds]]\nstation = \"7bay\"\n",
     {"c.toml:2:11: key 'output.dds[0].station': '7bay' is not a valid station name: it is a "
      "ROS 2 name token in the DDS topics rt/<station>/joint_states and the tf frames "
      "<station>/<joint>, which takes a letter first, then letters, digits and '_' only, never "
      "two '_' in a row (e.g. 's7bay')"}},
    {"dds_station_double_underscore",
     "[[output.dds]]\nstation = \"bay__1\"\n",
     {"c.toml:2:11: key 'output.dds[0].station': 'bay__1' is not a valid station name: it is a "
      "ROS 2 name token in the DDS topics rt/<station>/joint_states and the tf frames "
      "<station>/<joint>, which takes a letter first, then letters, digits and '_' only, never "
      "two '_' in a row (e.g. 'bay_1')"}},
    {"dds_two_leases_in_one_domain",
     "[[output.dds]]\nstation = \"a\"\n[[output.dds]]\nstation = \"b\"\nlease_s = 3\n",
     {"c.toml:5:11: key 'output.dds[1].lease_s': domain 0 has other interfaces or lease_s in "
      "output.dds[0] (one DDS configuration per domain: give every entry of a domain the same)"}},
    {"dds_lease_too_long",
     "[[output.dds]]\nlease_s = 30\n",
     {"c.toml:2:11: key 'output.dds[0].lease_s': expected a number 1..25, found 30"}},
    {"dds_station_rewritten_before",
     "[[output.dds]]\nstation = \"bench-1\"\n",
     {"c.toml:2:11: key 'output.dds[0].station': 'bench-1' is not a valid station name: it is "
      "a ROS 2 name token in the DDS topics rt/<station>/joint_states and the tf frames "
      "<station>/<joint>, which takes a letter first, then letters, digits and '_' only, never "
      "two '_' in a row (e.g. 'bench_1')"}},
    {"unknown_output_kind",
     "[[output.osc]]\nport = 1\n",
     {"c.toml:1:10: key 'output.osc': unknown key; expected one of: max_age_ms, vmc, dem_stream, "
      "dds"}},
    {"output_not_array",
     "[output]\nvmc = 3\n",
     {"c.toml:2:7: key 'output.vmc': expected an array of tables ([[output.vmc]]), found an "
      "integer"}},
    {"replay_without_file",
     "[source]\nkind = \"replay\"\n[replay]\nspeed = 2\n",
     {"c.toml:3:1: key 'replay.file': missing; expected a string"}},
    {"replay_missing_table",
     "[source]\nkind = \"replay\"\n",
     {"c.toml:0:0: key 'replay': missing; source kind \"replay\" needs a [replay] table with "
      "file"}},
    {"recording_enabled_without_path",
     "[recording]\nenabled = true\n",
     {"c.toml:1:1: key 'recording.path': missing; expected a string"}},
    {"bad_compression",
     "[recording]\ncompression = \"gzip\"\n",
     {"c.toml:2:15: key 'recording.compression': 'gzip' is not valid; expected one of: none, "
      "zstd, lz4"}},
    {"implausible_body",
     "[user.body]\nheight = 1.75\nupper_arm = 1.2\n",
     {"c.toml:1:1: key 'user.body': body measurement 'upper_arm' = 1.200000 m, expected 0.030000 "
      "to 0.800000 m"}},
    {"sim_devices_with_standard_station",
     "[simulation]\nstation = \"standard\"\n[[simulation.device]]\nslot = \"a\"\nkind = "
     "\"xsens_usb\"\nsegment = \"chest\"\n",
     {"c.toml:3:1: key 'simulation.device': only valid with station = \"custom\" (station "
      "\"standard\" has its own devices)"}},
    {"sim_device_problems",
     "[[simulation.device]]\nslot = \"a\"\nkind = \"xsens_usb\"\nhand = \"left\"\n"
     "[[simulation.device]]\nslot = \"a\"\nkind = \"robot\"\n",
     {"c.toml:1:1: key 'simulation.device[0].segment': missing; an IMU kind needs the body "
      "segment it sits on",
      "c.toml:4:8: key 'simulation.device[0].hand': only valid for glove kinds",
      "c.toml:6:8: key 'simulation.device[1].slot': slot 'a' used twice",
      "c.toml:7:8: key 'simulation.device[1].kind': 'robot' is not valid; expected one of: "
      "glove_5dt_14, glove_5dt_5, xsens_usb, xsens_can, hid_sensor"}},
    {"status_rate",
     "[status]\nrate_hz = 0\nsocket = 5\n",
     {"c.toml:2:11: key 'status.rate_hz': expected a number 0.5..60, found 0",
      "c.toml:3:10: key 'status.socket': expected a string, found an integer"}},
    {"empty_names",
     "[user]\nname = \"\"\n[[device]]\nname = \"\"\nprofile = \"xsens-mti-usb\"\n",
     {"c.toml:2:8: key 'user.name': expected a user name, found an empty string",
      "c.toml:4:8: key 'device[0].name': expected a device name, found an empty string"}},
    {"empty_recording_path",
     "[recording]\npath = \"\"\n",
     {"c.toml:2:8: key 'recording.path': expected a file or folder path, found an empty string"}},
    {"empty_unix_path",
     "[[output.dem_stream]]\nunix_path = \"\"\n",
     {"c.toml:2:13: key 'output.dem_stream[0].unix_path': expected a socket path, found an empty "
      "string"}},
    {"profile_dirs_not_strings",
     "[source]\nprofile_dirs = [\"a\", 1]\n",
     {"c.toml:2:22: key 'source.profile_dirs[1]': expected a string, found an integer"}},
    {"section_not_a_table",
     "fusion = 3\n",
     {"c.toml:1:10: key 'fusion': expected a table, found an integer"}},
};

INSTANTIATE_TEST_SUITE_P(Broken, ConfigErrors, ::testing::ValuesIn(kBroken),
                         [](const auto& p) { return std::string(p.param.name); });

}  // namespace
}  // namespace demtrack::daemon

namespace demtrack::daemon {
namespace {

TEST(ConfigLoader, ViewDefaultsToLoopback8080AndReadsItsTable) {
  const auto def = parse_config("", "a.toml");
  ASSERT_TRUE(def.config);
  EXPECT_TRUE(def.config->view.enabled);
  EXPECT_EQ(def.config->view.address, "127.0.0.1");
  EXPECT_EQ(def.config->view.port, 8080);
  const auto set =
      parse_config("[view]\nenabled = false\naddress = \"0.0.0.0\"\nport = 0\n", "a.toml");
  ASSERT_TRUE(set.config);
  EXPECT_FALSE(set.config->view.enabled);
  EXPECT_EQ(set.config->view.address, "0.0.0.0");
  EXPECT_EQ(set.config->view.port, 0);
}

TEST(ConfigLoader, ViewRefusesNamesPortsOutOfRangeAndUnknownKeys) {
  const auto r =
      parse_config("[view]\naddress = \"localhost\"\nport = 70000\ncolour = 1\n", "v.toml");
  ASSERT_FALSE(r.config);
  std::string all;
  for (const auto& e : r.errors) all += e.to_string() + "\n";
  EXPECT_NE(all.find("v.toml:2:"), std::string::npos) << all;
  EXPECT_NE(all.find("view.address"), std::string::npos) << all;
  EXPECT_NE(all.find("numeric IPv4 address"), std::string::npos) << all;
  EXPECT_NE(all.find("view.port"), std::string::npos) << all;
  EXPECT_NE(all.find("colour"), std::string::npos) << all;
}

}  // namespace
}  // namespace demtrack::daemon
