// The configuration sequence against the device-side responder: the
// happy path, device errors, timeouts with retries, stray traffic.
#include <gtest/gtest.h>

#include "devices/xbus/xbus_config.hpp"

namespace demtrack::xbus {
namespace {

constexpr std::int64_t kMs = 1'000'000;

OutputConfiguration wanted() {
  return {{{DataType::sample_time_fine, Precision::float32, EarthFrame::enu, 0xFFFF},
           {DataType::quaternion, Precision::float32, EarthFrame::enu, 100},
           {DataType::rate_of_turn, Precision::float32, EarthFrame::enu, 100}}};
}

// Runs host and device against each other; each exchange takes 1 ms.
void exchange(Configurator& host, DeviceResponder& device, std::int64_t& now, int rounds = 10) {
  for (int i = 0; i < rounds && !host.done() && !host.failed(); ++i) {
    for (const auto& cmd : host.take_outgoing()) {
      std::vector<Message> replies;
      device.on_host_message(cmd, replies);
      now += kMs;
      for (const auto& r : replies) host.on_message(r, now);
    }
    now += kMs;
    host.poll(now);
  }
}

TEST(XbusConfig, HappyPathReachesMeasurement) {
  Configurator host(wanted());
  DeviceResponder device({}, /*measuring=*/true);
  std::int64_t now = 0;
  host.start(now);
  EXPECT_EQ(host.state(), ConfigState::going_to_config);
  auto first = host.take_outgoing();
  ASSERT_EQ(first.size(), 1U);
  EXPECT_EQ(first[0].mid, mid::kGoToConfig);
  std::vector<Message> replies;
  device.on_host_message(first[0], replies);
  ASSERT_EQ(replies.size(), 1U);
  EXPECT_EQ(replies[0].mid, mid::kGoToConfigAck);
  host.on_message(replies[0], now);
  EXPECT_EQ(host.state(), ConfigState::setting_output);
  auto second = host.take_outgoing();
  ASSERT_EQ(second.size(), 1U);
  EXPECT_EQ(second[0].mid, mid::kSetOutputConfiguration);
  EXPECT_EQ(second[0].data, encode_output_configuration(wanted()));
  replies.clear();
  device.on_host_message(second[0], replies);
  ASSERT_EQ(replies.size(), 1U);
  EXPECT_EQ(replies[0].mid, mid::kOutputConfiguration);
  host.on_message(replies[0], now);
  EXPECT_EQ(host.state(), ConfigState::going_to_measurement);
  exchange(host, device, now);
  EXPECT_TRUE(host.done()) << host.error();
  EXPECT_TRUE(device.measuring());
  EXPECT_EQ(device.configuration(), wanted());
  EXPECT_EQ(host.accepted_configuration(), wanted());
  EXPECT_EQ(host.commands_sent(), 3);
}

TEST(XbusConfig, StreamingDataBeforeAckIsIgnored) {
  Configurator host(wanted());
  host.start(0);
  host.take_outgoing();
  host.on_message(Message{0xFF, mid::kMtData2, {0x10, 0x20, 2, 0, 1}}, kMs);
  host.on_message(Message{0xFF, mid::kGoToMeasurementAck, {}}, kMs);  // not the awaited ack
  EXPECT_EQ(host.state(), ConfigState::going_to_config);
  host.on_message(Message{0xFF, mid::kGoToConfigAck, {}}, 2 * kMs);
  EXPECT_EQ(host.state(), ConfigState::setting_output);
}

TEST(XbusConfig, DeviceErrorFailsWithCode) {
  Configurator host(wanted());
  DeviceResponder device;
  device.fail_next(mid::kSetOutputConfiguration, error_code::kInvalidParameter);
  std::int64_t now = 0;
  host.start(now);
  exchange(host, device, now);
  ASSERT_TRUE(host.failed());
  EXPECT_EQ(host.device_error_code(), error_code::kInvalidParameter);
  EXPECT_NE(host.error().find("0x21"), std::string::npos) << host.error();
  EXPECT_NE(host.error().find("SetOutputConfiguration"), std::string::npos) << host.error();
}

TEST(XbusConfig, TimeoutRetriesThenSucceeds) {
  Configurator host(wanted(), ConfiguratorOptions{100 * kMs, 2});
  DeviceResponder device;
  device.ignore_next(mid::kGoToConfig, 2);  // two GoToConfigs lost in the stream
  std::int64_t now = 0;
  host.start(now);
  for (int i = 0; i < 2; ++i) {
    for (const auto& cmd : host.take_outgoing()) {
      std::vector<Message> replies;
      device.on_host_message(cmd, replies);
      EXPECT_TRUE(replies.empty());
    }
    host.poll(now + 99 * kMs);
    EXPECT_TRUE(host.take_outgoing().empty());  // not yet timed out
    now += 100 * kMs;
    host.poll(now);
    EXPECT_EQ(host.state(), ConfigState::going_to_config);
  }
  exchange(host, device, now);
  EXPECT_TRUE(host.done()) << host.error();
  EXPECT_EQ(host.commands_sent(), 5);  // 3 GoToConfig + 2
}

TEST(XbusConfig, TimeoutGivesUpWithClearError) {
  Configurator host(wanted(), ConfiguratorOptions{50 * kMs, 1});
  host.start(0);
  EXPECT_EQ(host.take_outgoing().size(), 1U);
  host.poll(50 * kMs);
  EXPECT_EQ(host.take_outgoing().size(), 1U);  // one retry
  host.poll(100 * kMs);
  ASSERT_TRUE(host.failed());
  EXPECT_NE(host.error().find("no reply to GoToConfig (0x30) within 50 ms after 2 attempts"),
            std::string::npos)
      << host.error();
}

TEST(XbusConfig, EchoWithOtherDataIdsFails) {
  Configurator host(wanted());
  host.start(0);
  host.on_message(Message{0xFF, mid::kGoToConfigAck, {}}, 1);
  OutputConfiguration other = wanted();
  other.items.pop_back();
  host.on_message(Message{0xFF, mid::kOutputConfiguration, encode_output_configuration(other)}, 2);
  ASSERT_TRUE(host.failed());
  EXPECT_NE(host.error().find("different output configuration"), std::string::npos);
}

TEST(XbusConfig, ResponderRejectsConfigWhileMeasuringAndBadPayloads) {
  DeviceResponder device({}, true);
  std::vector<Message> r;
  device.on_host_message(Message{0xFF, mid::kSetOutputConfiguration, {0x10, 0x20, 0, 0}}, r);
  ASSERT_EQ(r.size(), 1U);
  EXPECT_EQ(r[0], (Message{0xFF, mid::kError, {error_code::kInvalidMessage}}));
  device.on_host_message(Message{0xFF, mid::kGoToConfig, {}}, r);
  device.on_host_message(Message{0xFF, mid::kSetOutputConfiguration, {0x10, 0x20, 0}}, r);
  EXPECT_EQ(r.back(), (Message{0xFF, mid::kError, {error_code::kInvalidParameter}}));
  device.on_host_message(Message{0xFF, 0x77, {}}, r);
  EXPECT_EQ(r.back(), (Message{0xFF, mid::kError, {error_code::kInvalidMessage}}));
  std::string why;
  EXPECT_FALSE(device.measurement(ImuSample{}, why));
  EXPECT_EQ(why, "device is in config mode");
}

TEST(XbusConfig, ResponderMeasurementUsesConfiguration) {
  DeviceResponder device(wanted(), true);
  ImuSample s;
  s.device_ns = 5'000'000;
  s.gyro = Eigen::Vector3d(1, 2, 3);
  std::string why;
  const auto m = device.measurement(s, why);
  ASSERT_TRUE(m) << why;
  EXPECT_EQ(m->mid, mid::kMtData2);
  // SampleTimeFine (7 bytes) + RateOfTurn float32 (15 bytes); no orientation in the sample.
  EXPECT_EQ(m->data.size(), 7U + 15U);
}

TEST(XbusConfig, RestartAfterFailure) {
  Configurator host(wanted(), ConfiguratorOptions{10 * kMs, 0});
  host.start(0);
  host.take_outgoing();
  host.poll(10 * kMs);
  ASSERT_TRUE(host.failed());
  DeviceResponder device;
  std::int64_t now = 20 * kMs;
  host.start(now);
  EXPECT_TRUE(host.error().empty());
  exchange(host, device, now);
  EXPECT_TRUE(host.done()) << host.error();
}

}  // namespace
}  // namespace demtrack::xbus
