// The power-up / reset handshake in the order of Xsens' MT Low-Level
// Communication Protocol documentation (and of Xsens' public example host
// code, which waits for WakeUp and answers WakeUpAck): the host sends
// Reset, the device answers ResetAck (0x41) and, restarted, sends WakeUp
// (0x3E); a host that answers WakeUpAck (0x3F) in time finds it in config
// mode, else it measures with its stored configuration. The responder used
// to answer a host's WakeUp with WakeUpAck and Reset with an error.
#include <gtest/gtest.h>

#include "devices/xbus/xbus_config.hpp"

namespace demtrack::xbus {
namespace {

constexpr std::int64_t kMs = 1'000'000;

OutputConfiguration stored() {
  return {{{DataType::packet_counter, Precision::float32, EarthFrame::enu, 0xFFFF},
           {DataType::acceleration, Precision::float32, EarthFrame::enu, 100}}};
}

OutputConfiguration wanted() {
  return {{{DataType::sample_time_fine, Precision::float32, EarthFrame::enu, 0xFFFF},
           {DataType::quaternion, Precision::float32, EarthFrame::enu, 100}}};
}

std::vector<std::uint8_t> mids(const std::vector<Message>& ms) {
  std::vector<std::uint8_t> out;
  out.reserve(ms.size());
  for (const auto& m : ms) out.push_back(m.mid);
  return out;
}

TEST(XbusWakeUp, ResetIsAnsweredWithResetAckThenWakeUp) {
  DeviceResponder device(stored(), /*measuring=*/true);
  std::vector<Message> replies;
  device.on_host_message({kMasterBusId, mid::kReset, {}}, replies);
  EXPECT_EQ(mids(replies), (std::vector<std::uint8_t>{mid::kResetAck, mid::kWakeUp}));
  EXPECT_TRUE(device.awaiting_wakeup_ack());
  EXPECT_FALSE(device.measuring());
  // The host's WakeUpAck: config mode, no reply.
  replies.clear();
  device.on_host_message({kMasterBusId, mid::kWakeUpAck, {}}, replies);
  EXPECT_TRUE(replies.empty());
  EXPECT_FALSE(device.awaiting_wakeup_ack());
  EXPECT_FALSE(device.measuring());
  // Config commands are accepted right away.
  device.on_host_message(
      {kMasterBusId, mid::kSetOutputConfiguration, encode_output_configuration(wanted())}, replies);
  EXPECT_EQ(mids(replies), (std::vector<std::uint8_t>{mid::kOutputConfiguration}));
}

TEST(XbusWakeUp, UnansweredWakeUpStartsMeasuringWithTheStoredConfiguration) {
  DeviceResponder device(stored(), /*measuring=*/false);
  EXPECT_EQ(device.power_up().mid, mid::kWakeUp);
  device.wakeup_window_elapsed();
  EXPECT_TRUE(device.measuring());
  EXPECT_EQ(device.configuration(), stored());
  std::string error;
  ImuSample s;
  s.counter = 7;
  EXPECT_TRUE(device.measurement(s, error).has_value()) << error;
  // A late WakeUpAck is no longer part of any handshake.
  std::vector<Message> replies;
  device.on_host_message({kMasterBusId, mid::kWakeUpAck, {}}, replies);
  ASSERT_EQ(mids(replies), (std::vector<std::uint8_t>{mid::kError}));
  EXPECT_EQ(replies[0].data, (std::vector<std::uint8_t>{error_code::kInvalidMessage}));
}

TEST(XbusWakeUp, OnlyTheDeviceSendsWakeUp) {
  DeviceResponder device(stored(), /*measuring=*/false);
  std::vector<Message> replies;
  device.on_host_message({kMasterBusId, mid::kWakeUp, {}}, replies);
  ASSERT_EQ(mids(replies), (std::vector<std::uint8_t>{mid::kError}));
  EXPECT_EQ(replies[0].data, (std::vector<std::uint8_t>{error_code::kInvalidMessage}));
}

TEST(XbusWakeUp, HostAnswersAWakeUpDuringItsSequenceAndGoesOn) {
  // The device restarts while the host waits for GoToConfigAck (it was
  // replugged, or its watchdog fired): the host answers WakeUpAck, which
  // leaves the device in config mode, and goes on with the configuration.
  Configurator host(wanted());
  DeviceResponder device(stored(), /*measuring=*/true);
  std::int64_t now = 0;
  host.start(now);
  ASSERT_EQ(mids(host.take_outgoing()), (std::vector<std::uint8_t>{mid::kGoToConfig}));
  // GoToConfig lost; the device announces itself instead.
  now += kMs;
  host.on_message(device.power_up(), now);
  const auto out = host.take_outgoing();
  ASSERT_EQ(mids(out), (std::vector<std::uint8_t>{mid::kWakeUpAck, mid::kSetOutputConfiguration}));
  EXPECT_EQ(host.wakeups_answered(), 1);
  EXPECT_EQ(host.state(), ConfigState::setting_output);
  for (int round = 0; round < 4 && !host.done() && !host.failed(); ++round) {
    const auto cmds = round == 0 ? out : host.take_outgoing();
    for (const auto& cmd : cmds) {
      std::vector<Message> replies;
      device.on_host_message(cmd, replies);
      now += kMs;
      for (const auto& r : replies) host.on_message(r, now);
    }
  }
  EXPECT_TRUE(host.done()) << host.error();
  EXPECT_TRUE(device.measuring());
  EXPECT_EQ(device.configuration(), wanted());
}

TEST(XbusWakeUp, HostLeavesAWakeUpAloneOutsideItsSequence) {
  Configurator host(wanted());
  host.on_message({kMasterBusId, mid::kWakeUp, {}}, 0);  // idle: not ours to answer
  EXPECT_TRUE(host.take_outgoing().empty());
  EXPECT_EQ(host.wakeups_answered(), 0);
}

}  // namespace
}  // namespace demtrack::xbus
