// XbusDeviceSetup driven directly, with an xbus::DeviceResponder as the
// MTi: the writer feeds each command to the responder and queues its
// replies as IN packets, which the test hands back through on_packet()
// with explicit clock values (no sleeping, no threads). Also: which
// profiles need the start sequence, and the profile keys xbus.setup and
// xbus.out_endpoint.
#include "daemon/station/xbus_device_setup.hpp"

#include <gtest/gtest.h>

#include <deque>
#include <string>
#include <vector>

#include "devices/xbus/xbus_config.hpp"
#include "devices/xbus/xbus_frame.hpp"
#include "devices/xbus/xbus_mtdata2.hpp"
#include "live_test_support.hpp"

namespace demtrack::daemon {
namespace {

using Kind = XbusDeviceSetup::Outcome::Kind;
using State = XbusDeviceSetup::State;
namespace mid = xbus::mid;

constexpr std::int64_t kMs = 1'000'000;
constexpr std::uint8_t kOutEndpoint = 0x02;

XbusSetupOptions test_options() {
  XbusSetupOptions o;
  o.configurator.reply_timeout_ns = 100 * kMs;
  o.configurator.retries = 2;
  o.write_timeout = std::chrono::milliseconds(77);
  o.retry_initial = std::chrono::milliseconds(50);
  o.retry_max = std::chrono::milliseconds(200);
  return o;
}

Packet in_packet(const std::vector<xbus::Message>& messages, std::int64_t t_ns = 0) {
  Packet p;
  p.device_id = "usb:03880001";
  p.transport = Transport::usb;
  p.kind = PacketKind::usb_in;
  p.endpoint = 0x81;
  p.t_ns = t_ns;
  for (const auto& m : messages) {
    const auto b = xbus::encode(m);
    p.bytes.insert(p.bytes.end(), b.begin(), b.end());
  }
  return p;
}

// The MTi under test and the setup that drives it.
struct Bench {
  explicit Bench(xbus::OutputConfiguration stored = test::mt_manager_configuration(),
                 bool measuring = true, XbusSetupOptions options = test_options())
      : device(std::move(stored), measuring),
        setup(test::mti_profile_configuration(), kOutEndpoint, options,
              [this](const drivers::OutMessage& m) { return write(m); }) {}
  Bench(const Bench&) = delete;
  Bench& operator=(const Bench&) = delete;

  drivers::WriteResult write(const drivers::OutMessage& m) {
    written.push_back(m);
    drivers::WriteResult r;
    if (fail_writes_from >= 0 && static_cast<int>(written.size()) > fail_writes_from) {
      r.error = drivers::TransportError{drivers::ErrorKind::io, 5, "usb:03880001: write timed out"};
      return r;
    }
    r.transferred = m.data.size();
    DecodeErrors errors;
    xbus::StreamReassembler host(errors);
    host.feed(m.data);
    xbus::Message msg;
    while (host.next(msg)) {
      host_mids.push_back(msg.mid);
      if (silent) continue;
      if (always_fail_mid && *always_fail_mid == msg.mid)
        device.fail_next(msg.mid, always_fail_code);
      std::vector<xbus::Message> replies;
      device.on_host_message(msg, replies);
      for (const auto& reply : replies) inbox.push_back(in_packet({reply}));
    }
    return r;
  }

  // An MTData2 message as the device would send it now (its current
  // configuration).
  xbus::Message mtdata2(std::uint64_t n) const {
    std::string why;
    auto m = device.measurement(test::mti_sample(n), why);
    EXPECT_TRUE(m) << why;
    return m ? *m : xbus::Message{};
  }

  // Hands every queued reply to the setup at `now_ns` (new replies, caused
  // by the commands they trigger, included); returns the outcomes that are
  // not none, in order.
  std::vector<XbusDeviceSetup::Outcome> deliver(std::int64_t now_ns) {
    std::vector<XbusDeviceSetup::Outcome> out;
    while (!inbox.empty()) {
      Packet p = std::move(inbox.front());
      inbox.pop_front();
      auto o = setup.on_packet(p, now_ns);
      if (o.kind != Kind::none) out.push_back(std::move(o));
    }
    return out;
  }

  xbus::DeviceResponder device;
  std::vector<drivers::OutMessage> written;
  std::vector<std::uint8_t> host_mids;
  std::deque<Packet> inbox;
  bool silent = false;                          // commands are never answered
  std::optional<std::uint8_t> always_fail_mid;  // every such command gets Error
  std::uint8_t always_fail_code = xbus::error_code::kInvalidParameter;
  int fail_writes_from = -1;  // writes after this many succeed fail (-1: never)
  XbusDeviceSetup setup;
};

const std::vector<std::uint8_t> kSequence = {mid::kGoToConfig, mid::kSetOutputConfiguration,
                                             mid::kGoToMeasurement};

TEST(XbusDeviceSetup, DrivesAMeasuringDeviceIntoTheWantedConfiguration) {
  Bench b;
  EXPECT_EQ(b.setup.state(), State::idle);
  const auto started = b.setup.begin(10 * kMs);
  EXPECT_EQ(started.kind, Kind::none);
  EXPECT_EQ(b.setup.state(), State::running);
  ASSERT_EQ(b.host_mids, std::vector<std::uint8_t>{mid::kGoToConfig});

  const auto outcomes = b.deliver(11 * kMs);
  ASSERT_EQ(outcomes.size(), 1u);
  EXPECT_EQ(outcomes[0].kind, Kind::measuring);
  EXPECT_EQ(outcomes[0].message, "xbus setup: measuring, 8 outputs configured");
  EXPECT_TRUE(outcomes[0].report);
  EXPECT_EQ(b.setup.state(), State::measuring);
  EXPECT_EQ(b.host_mids, kSequence);

  // Every command a usb_out on the profile's endpoint with the write timeout.
  ASSERT_EQ(b.written.size(), 3u);
  for (const auto& w : b.written) {
    EXPECT_EQ(w.request, drivers::Request::usb_out);
    EXPECT_EQ(w.endpoint, kOutEndpoint);
    EXPECT_EQ(w.timeout, std::chrono::milliseconds(77));
  }
  // SetOutputConfiguration carried the wanted configuration, the device took it.
  EXPECT_EQ(b.written[1].data,
            xbus::encode(xbus::Message{
                xbus::kMasterBusId, mid::kSetOutputConfiguration,
                xbus::encode_output_configuration(test::mti_profile_configuration())}));
  EXPECT_EQ(b.setup.accepted_configuration(), test::mti_profile_configuration());
  EXPECT_EQ(b.device.configuration(), test::mti_profile_configuration());
  EXPECT_TRUE(b.device.measuring());

  const auto& c = b.setup.counters();
  EXPECT_EQ(c.sequences, 1u);
  EXPECT_EQ(c.failures, 0u);
  EXPECT_EQ(c.commands_written, 3u);
  EXPECT_EQ(c.ignored_mtdata2, 0u);
  EXPECT_EQ(c.dropped_packets, 2u);  // the two replies before the ack's packet
  EXPECT_EQ(b.setup.framing_errors().total(), 0u);

  // Measuring: later packets are the caller's, neither consumed nor counted.
  EXPECT_EQ(b.setup.on_packet(in_packet({b.mtdata2(1)}), 12 * kMs).kind, Kind::none);
  EXPECT_EQ(b.setup.poll(10'000 * kMs).kind, Kind::none);
  EXPECT_EQ(b.setup.counters().dropped_packets, 2u);
  EXPECT_EQ(b.setup.counters().ignored_mtdata2, 0u);
  EXPECT_EQ(b.written.size(), 3u);
}

TEST(XbusDeviceSetup, ConfiguresADeviceThatPowersUpInConfigMode) {
  Bench b(xbus::OutputConfiguration{}, /*measuring=*/false);
  b.setup.begin(0);
  const auto outcomes = b.deliver(1 * kMs);
  ASSERT_EQ(outcomes.size(), 1u);
  EXPECT_EQ(outcomes[0].kind, Kind::measuring);
  EXPECT_EQ(b.host_mids, kSequence);
  EXPECT_EQ(b.setup.accepted_configuration(), test::mti_profile_configuration());
}

TEST(XbusDeviceSetup, ThePacketHoldingTheGoToMeasurementAckIsTheOneReportedMeasuring) {
  Bench b;
  b.setup.begin(0);
  // GoToConfigAck, then the OutputConfiguration echo: each consumed.
  ASSERT_EQ(b.inbox.size(), 1u);
  EXPECT_EQ(b.setup.on_packet(b.inbox.front(), 1 * kMs).kind, Kind::none);
  b.inbox.pop_front();
  ASSERT_EQ(b.inbox.size(), 1u);
  EXPECT_EQ(b.setup.on_packet(b.inbox.front(), 2 * kMs).kind, Kind::none);
  b.inbox.pop_front();
  // The device answers GoToMeasurement with its ack and, in the same
  // transfer, the first MTData2 of the new configuration.
  ASSERT_EQ(b.inbox.size(), 1u);
  Packet ack = b.inbox.front();
  b.inbox.pop_front();
  ASSERT_EQ(ack.bytes,
            xbus::encode(xbus::Message{xbus::kMasterBusId, mid::kGoToMeasurementAck, {}}));
  const auto first = xbus::encode(b.mtdata2(0));
  ack.bytes.insert(ack.bytes.end(), first.begin(), first.end());
  const auto o = b.setup.on_packet(ack, 3 * kMs);
  EXPECT_EQ(o.kind, Kind::measuring);
  EXPECT_EQ(b.setup.state(), State::measuring);
  // Not counted as dropped (the caller decodes it), nor its MTData2 as ignored.
  EXPECT_EQ(b.setup.counters().dropped_packets, 2u);
  EXPECT_EQ(b.setup.counters().ignored_mtdata2, 0u);
}

TEST(XbusDeviceSetup, MtData2BeforeMeasuringIsCountedAndNeverPassedOn) {
  Bench b;
  const xbus::Message old = b.mtdata2(0);  // the device's stored configuration
  b.setup.begin(0);
  // Still streaming: MTData2 of the old configuration ahead of the ack,
  // in separate transfers and in the one that holds the ack.
  EXPECT_EQ(b.setup.on_packet(in_packet({old}), 1 * kMs).kind, Kind::none);
  EXPECT_EQ(b.setup.on_packet(in_packet({old, old}), 1 * kMs).kind, Kind::none);
  ASSERT_EQ(b.inbox.size(), 1u);
  Packet ack = b.inbox.front();
  b.inbox.pop_front();
  Packet with_old = in_packet({old});
  with_old.bytes.insert(with_old.bytes.end(), ack.bytes.begin(), ack.bytes.end());
  EXPECT_EQ(b.setup.on_packet(with_old, 2 * kMs).kind, Kind::none);
  EXPECT_EQ(b.setup.counters().ignored_mtdata2, 4u);
  EXPECT_EQ(b.host_mids,
            (std::vector<std::uint8_t>{mid::kGoToConfig, mid::kSetOutputConfiguration}));
  // A transfer that is not usb_in (a control reply, say) is not a reply.
  Packet control = b.inbox.front();
  control.kind = PacketKind::usb_control;
  EXPECT_EQ(b.setup.on_packet(control, 3 * kMs).kind, Kind::none);
  EXPECT_EQ(b.host_mids.size(), 2u);
  const auto outcomes = b.deliver(4 * kMs);
  ASSERT_EQ(outcomes.size(), 1u);
  EXPECT_EQ(outcomes[0].kind, Kind::measuring);
  EXPECT_EQ(b.setup.counters().ignored_mtdata2, 4u);
  EXPECT_EQ(b.setup.counters().dropped_packets, 5u);
}

TEST(XbusDeviceSetup, ADeviceErrorFailsWithTheReasonAndIsRetriedAfterTheBackOff) {
  Bench b;
  b.device.fail_next(mid::kSetOutputConfiguration, xbus::error_code::kInvalidParameter);
  b.setup.begin(100 * kMs);
  const auto outcomes = b.deliver(101 * kMs);
  ASSERT_EQ(outcomes.size(), 1u);
  EXPECT_EQ(outcomes[0].kind, Kind::failed);
  EXPECT_EQ(outcomes[0].message,
            "xbus setup: device error 0x21 (invalid parameter) in reply to "
            "SetOutputConfiguration (0xc0)");
  EXPECT_TRUE(outcomes[0].report);
  EXPECT_EQ(b.setup.state(), State::failed);
  EXPECT_EQ(b.setup.retry_at_ns(), 151 * kMs);  // failed at 101 ms + 50 ms
  EXPECT_EQ(b.setup.counters().failures, 1u);
  EXPECT_EQ(b.host_mids,
            (std::vector<std::uint8_t>{mid::kGoToConfig, mid::kSetOutputConfiguration}));

  // Packets while failed are dropped; nothing is written before the retry.
  const xbus::Message stray{xbus::kMasterBusId, mid::kGoToConfigAck, {}};
  EXPECT_EQ(b.setup.on_packet(in_packet({stray}), 120 * kMs).kind, Kind::none);
  EXPECT_EQ(b.setup.poll(150 * kMs).kind, Kind::none);
  EXPECT_EQ(b.setup.state(), State::failed);
  EXPECT_EQ(b.written.size(), 2u);

  // The retry: a fresh sequence from GoToConfig, which now succeeds.
  EXPECT_EQ(b.setup.poll(151 * kMs).kind, Kind::none);
  EXPECT_EQ(b.setup.state(), State::running);
  EXPECT_EQ(b.setup.counters().sequences, 2u);
  const auto retried = b.deliver(152 * kMs);
  ASSERT_EQ(retried.size(), 1u);
  EXPECT_EQ(retried[0].kind, Kind::measuring);
  EXPECT_TRUE(retried[0].report);
  EXPECT_EQ(b.host_mids, (std::vector<std::uint8_t>{mid::kGoToConfig, mid::kSetOutputConfiguration,
                                                    mid::kGoToConfig, mid::kSetOutputConfiguration,
                                                    mid::kGoToMeasurement}));
  EXPECT_EQ(b.setup.accepted_configuration(), test::mti_profile_configuration());
  EXPECT_EQ(b.setup.counters().failures, 1u);
}

TEST(XbusDeviceSetup, ErrorsNameTheCommandTheyAnswer) {
  struct Case {
    std::uint8_t mid;
    std::uint8_t code;
    const char* message;
  };
  const Case cases[] = {
      {mid::kGoToConfig, xbus::error_code::kInvalidMessage,
       "xbus setup: device error 0x04 (invalid message) in reply to GoToConfig (0x30)"},
      {mid::kGoToMeasurement, xbus::error_code::kInvalidPeriod,
       "xbus setup: device error 0x03 (invalid period) in reply to GoToMeasurement (0x10)"},
      {mid::kSetOutputConfiguration, 0x9a,
       "xbus setup: device error 0x9a (unknown code) in reply to SetOutputConfiguration (0xc0)"},
  };
  for (const Case& c : cases) {
    Bench b;
    b.device.fail_next(c.mid, c.code);
    b.setup.begin(0);
    const auto outcomes = b.deliver(1 * kMs);
    ASSERT_EQ(outcomes.size(), 1u) << c.message;
    EXPECT_EQ(outcomes[0].kind, Kind::failed);
    EXPECT_EQ(outcomes[0].message, c.message);
    EXPECT_EQ(b.setup.state(), State::failed);
  }
}

TEST(XbusDeviceSetup, BackOffDoublesPerConsecutiveFailureAndIsCapped) {
  Bench b;
  b.always_fail_mid = mid::kSetOutputConfiguration;
  std::int64_t now = 0;
  b.setup.begin(now);
  auto outcomes = b.deliver(now);
  ASSERT_EQ(outcomes.size(), 1u);
  EXPECT_TRUE(outcomes[0].report);
  const std::string first = outcomes[0].message;
  // 50, 100, 200 (the cap), 200, ... ms.
  const std::int64_t expected[] = {50 * kMs, 100 * kMs, 200 * kMs, 200 * kMs, 200 * kMs};
  for (std::size_t i = 0; i < std::size(expected); ++i) {
    ASSERT_EQ(b.setup.state(), State::failed) << i;
    EXPECT_EQ(b.setup.retry_at_ns() - now, expected[i]) << i;
    now = b.setup.retry_at_ns();
    EXPECT_EQ(b.setup.poll(now - 1).kind, Kind::none);
    EXPECT_EQ(b.setup.state(), State::failed);
    EXPECT_EQ(b.setup.poll(now).kind, Kind::none);
    outcomes = b.deliver(now);
    ASSERT_EQ(outcomes.size(), 1u) << i;
    EXPECT_EQ(outcomes[0].kind, Kind::failed);
    // The same refusal again: counted, not reported again.
    EXPECT_EQ(outcomes[0].message, first);
    EXPECT_FALSE(outcomes[0].report) << i;
  }
  EXPECT_EQ(b.setup.counters().sequences, 6u);
  EXPECT_EQ(b.setup.counters().failures, 6u);

  // A new open (begin) forgets the back-off: the initial one again.
  b.setup.begin(now);
  outcomes = b.deliver(now);
  ASSERT_EQ(outcomes.size(), 1u);
  EXPECT_EQ(b.setup.retry_at_ns() - now, 50 * kMs);
  EXPECT_TRUE(outcomes[0].report);  // a new device session reports again
}

TEST(XbusDeviceSetup, OnlyAChangedFailureIsReportedAgain) {
  Bench b;
  b.always_fail_mid = mid::kSetOutputConfiguration;
  b.setup.begin(0);
  auto o = b.deliver(0);
  ASSERT_EQ(o.size(), 1u);
  EXPECT_TRUE(o[0].report);
  b.setup.poll(b.setup.retry_at_ns());
  o = b.deliver(b.setup.retry_at_ns());
  ASSERT_EQ(o.size(), 1u);
  EXPECT_FALSE(o[0].report);
  // A different reason is news.
  b.always_fail_code = xbus::error_code::kInvalidMessage;
  const std::int64_t t = b.setup.retry_at_ns();
  b.setup.poll(t);
  o = b.deliver(t);
  ASSERT_EQ(o.size(), 1u);
  EXPECT_TRUE(o[0].report);
  EXPECT_NE(o[0].message.find("0x04 (invalid message)"), std::string::npos) << o[0].message;
  // Success clears the memory: the next failure (after a re-plug) reports.
  b.always_fail_mid.reset();
  b.setup.poll(b.setup.retry_at_ns());
  o = b.deliver(b.setup.retry_at_ns());
  ASSERT_EQ(o.size(), 1u);
  EXPECT_EQ(o[0].kind, Kind::measuring);
}

TEST(XbusDeviceSetup, NoReplyIsResentThenFails) {
  Bench b;
  b.silent = true;
  b.setup.begin(0);
  EXPECT_EQ(b.written.size(), 1u);
  EXPECT_EQ(b.setup.poll(99 * kMs).kind, Kind::none);
  EXPECT_EQ(b.written.size(), 1u);
  EXPECT_EQ(b.setup.poll(100 * kMs).kind, Kind::none);  // first resend
  EXPECT_EQ(b.written.size(), 2u);
  EXPECT_EQ(b.setup.poll(150 * kMs).kind, Kind::none);
  EXPECT_EQ(b.setup.poll(200 * kMs).kind, Kind::none);  // second resend
  EXPECT_EQ(b.written.size(), 3u);
  EXPECT_EQ(b.host_mids, (std::vector<std::uint8_t>(3, mid::kGoToConfig)));
  const auto o = b.setup.poll(300 * kMs);
  EXPECT_EQ(o.kind, Kind::failed);
  EXPECT_EQ(o.message, "xbus setup: no reply to GoToConfig (0x30) within 100 ms after 3 attempts");
  EXPECT_TRUE(o.report);
  EXPECT_EQ(b.setup.state(), State::failed);
  EXPECT_EQ(b.setup.retry_at_ns(), 350 * kMs);
  EXPECT_EQ(b.setup.counters().commands_written, 3u);
  EXPECT_EQ(b.setup.counters().failures, 1u);

  // It answers again: the retry goes through.
  b.silent = false;
  b.setup.poll(350 * kMs);
  const auto outcomes = b.deliver(351 * kMs);
  ASSERT_EQ(outcomes.size(), 1u);
  EXPECT_EQ(outcomes[0].kind, Kind::measuring);
}

TEST(XbusDeviceSetup, ALostCommandIsResentAndTheSequenceCompletes) {
  Bench b;
  b.device.ignore_next(mid::kSetOutputConfiguration);  // lost in a busy stream
  b.setup.begin(0);
  EXPECT_TRUE(b.deliver(1 * kMs).empty());
  EXPECT_EQ(b.setup.state(), State::running);
  EXPECT_EQ(b.setup.poll(101 * kMs).kind, Kind::none);  // 100 ms after it was sent
  const auto outcomes = b.deliver(102 * kMs);
  ASSERT_EQ(outcomes.size(), 1u);
  EXPECT_EQ(outcomes[0].kind, Kind::measuring);
  EXPECT_EQ(b.host_mids,
            (std::vector<std::uint8_t>{mid::kGoToConfig, mid::kSetOutputConfiguration,
                                       mid::kSetOutputConfiguration, mid::kGoToMeasurement}));
  EXPECT_EQ(b.setup.counters().commands_written, 4u);
  EXPECT_EQ(b.setup.counters().failures, 0u);
}

TEST(XbusDeviceSetup, ADeviceThatRestartsIsWokenIntoConfigModeAndConfigured) {
  // The MTi restarts while GoToConfig is on its way (lost with the reset):
  // it announces itself with WakeUp, the host answers WakeUpAck in the
  // same pump round (well inside the device's 500 ms window), which leaves
  // it in config mode, and the sequence goes on from SetOutputConfiguration.
  Bench b;
  b.device.ignore_next(mid::kGoToConfig);
  b.setup.begin(0);
  b.inbox.push_back(in_packet({b.device.power_up()}));
  const auto outcomes = b.deliver(2 * kMs);
  ASSERT_EQ(outcomes.size(), 1u);
  EXPECT_EQ(outcomes[0].kind, Kind::measuring);
  EXPECT_EQ(b.host_mids,
            (std::vector<std::uint8_t>{mid::kGoToConfig, mid::kWakeUpAck,
                                       mid::kSetOutputConfiguration, mid::kGoToMeasurement}));
  EXPECT_FALSE(b.device.awaiting_wakeup_ack());
  EXPECT_TRUE(b.device.measuring());
  EXPECT_EQ(b.device.configuration(), test::mti_profile_configuration());
  EXPECT_EQ(b.setup.counters().failures, 0u);
}

TEST(XbusDeviceSetup, AFailedWriteFailsAtOnce) {
  Bench b;
  b.fail_writes_from = 0;
  const auto o = b.setup.begin(5 * kMs);
  EXPECT_EQ(o.kind, Kind::failed);
  EXPECT_EQ(o.message,
            "xbus setup: writing Xbus message 0x30 failed: usb:03880001: write timed out");
  EXPECT_TRUE(o.report);
  EXPECT_EQ(b.setup.state(), State::failed);
  EXPECT_EQ(b.setup.retry_at_ns(), 55 * kMs);
  EXPECT_EQ(b.setup.counters().commands_written, 0u);
  EXPECT_EQ(b.setup.counters().failures, 1u);

  // Mid-sequence: the SetOutputConfiguration write fails.
  Bench m;
  m.fail_writes_from = 1;
  EXPECT_EQ(m.setup.begin(0).kind, Kind::none);
  const auto outcomes = m.deliver(1 * kMs);
  ASSERT_EQ(outcomes.size(), 1u);
  EXPECT_EQ(outcomes[0].kind, Kind::failed);
  EXPECT_EQ(outcomes[0].message,
            "xbus setup: writing Xbus message 0xc0 failed: usb:03880001: write timed out");
  EXPECT_EQ(m.setup.state(), State::failed);
  EXPECT_EQ(m.setup.counters().commands_written, 1u);
  // The retry's write fails the same way: not reported again.
  m.setup.poll(m.setup.retry_at_ns());
  EXPECT_EQ(m.setup.state(), State::failed);
  EXPECT_EQ(m.setup.counters().failures, 2u);
}

TEST(XbusDeviceSetup, ARepeatedWriteFailureIsNotReportedAgain) {
  Bench b;
  b.fail_writes_from = 0;
  EXPECT_TRUE(b.setup.begin(0).report);
  const auto o = b.setup.poll(b.setup.retry_at_ns());
  EXPECT_EQ(o.kind, Kind::failed);
  EXPECT_FALSE(o.report);
  EXPECT_EQ(b.setup.counters().failures, 2u);
  EXPECT_EQ(b.setup.counters().sequences, 2u);
}

TEST(XbusDeviceSetup, CancelGoesIdleAndStopsEverything) {
  Bench b;
  b.setup.begin(0);
  b.setup.cancel();
  EXPECT_EQ(b.setup.state(), State::idle);
  // Late replies and timeouts of the cancelled sequence change nothing.
  EXPECT_TRUE(b.deliver(1 * kMs).empty());
  EXPECT_EQ(b.setup.poll(10'000 * kMs).kind, Kind::none);
  EXPECT_EQ(b.setup.state(), State::idle);
  EXPECT_EQ(b.written.size(), 1u);

  // Cancelled while failed: no retry either.
  Bench f;
  f.fail_writes_from = 0;
  f.setup.begin(0);
  ASSERT_EQ(f.setup.state(), State::failed);
  f.setup.cancel();
  EXPECT_EQ(f.setup.poll(10'000 * kMs).kind, Kind::none);
  EXPECT_EQ(f.setup.state(), State::idle);
  EXPECT_EQ(f.written.size(), 1u);

  // The next open starts from scratch.
  EXPECT_EQ(b.setup.begin(20'000 * kMs).kind, Kind::none);
  EXPECT_EQ(b.setup.state(), State::running);
  const auto outcomes = b.deliver(20'001 * kMs);
  ASSERT_EQ(outcomes.size(), 1u);
  EXPECT_EQ(outcomes[0].kind, Kind::measuring);
}

TEST(XbusDeviceSetup, StateNames) {
  EXPECT_EQ(to_string(State::idle), "idle");
  EXPECT_EQ(to_string(State::running), "running");
  EXPECT_EQ(to_string(State::measuring), "measuring");
  EXPECT_EQ(to_string(State::failed), "failed");
}

// --- which profiles need the start sequence ---

TEST(NeedsXbusSetup, OnlyXbusOverUsbWithSetupConfigure) {
  DeviceProfile mti = test::builtin_profile("xsens-mti-usb");
  ASSERT_TRUE(mti.xbus);
  EXPECT_EQ(mti.xbus->setup, XbusSetup::configure);
  EXPECT_TRUE(needs_xbus_setup(mti));
  DeviceProfile left_alone = mti;
  left_alone.xbus->setup = XbusSetup::none;
  EXPECT_FALSE(needs_xbus_setup(left_alone));
  DeviceProfile no_options = mti;
  no_options.xbus.reset();
  EXPECT_FALSE(needs_xbus_setup(no_options));
  for (const char* name :
       {"5dt-ultra-14-right", "5dt-ultra-5-left", "hid-sensor-imu", "xsens-mti680-can"}) {
    EXPECT_FALSE(needs_xbus_setup(test::builtin_profile(name))) << name;
  }
}

// --- profile keys xbus.setup and xbus.out_endpoint ---

constexpr const char* kHead =
    "name = \"t\"\ncodec = \"xbus\"\n[match]\ntransport = \"usb\"\n"
    "vid = 0x2639\n[xbus]\n";
constexpr const char* kOutput = "[[xbus.output]]\ndata = \"quaternion\"\nrate_hz = 100\n";

ProfileLoadResult parse_xbus(const std::string& keys) {
  return parse_profile(std::string(kHead) + keys + kOutput, "dir/t.toml");
}

TEST(XbusProfileKeys, SetupAndOutEndpoint) {
  auto r = parse_xbus("");
  ASSERT_TRUE(r.profile) << r.errors[0].to_string();
  EXPECT_EQ(r.profile->xbus->setup, XbusSetup::configure);
  EXPECT_EQ(r.profile->xbus->out_endpoint, 0);

  r = parse_xbus("setup = \"none\"\n");
  ASSERT_TRUE(r.profile) << r.errors[0].to_string();
  EXPECT_EQ(r.profile->xbus->setup, XbusSetup::none);
  EXPECT_FALSE(needs_xbus_setup(*r.profile));

  r = parse_xbus("setup = \"configure\"\nout_endpoint = 0x02\n");
  ASSERT_TRUE(r.profile) << r.errors[0].to_string();
  EXPECT_EQ(r.profile->xbus->setup, XbusSetup::configure);
  EXPECT_EQ(r.profile->xbus->out_endpoint, 2);
  EXPECT_TRUE(needs_xbus_setup(*r.profile));

  r = parse_xbus("out_endpoint = 15\n");
  ASSERT_TRUE(r.profile) << r.errors[0].to_string();
  EXPECT_EQ(r.profile->xbus->out_endpoint, 15);

  EXPECT_EQ(to_string(XbusSetup::configure), "configure");
  EXPECT_EQ(to_string(XbusSetup::none), "none");
}

TEST(XbusProfileKeys, BadValuesAreClearErrors) {
  struct Case {
    const char* keys;
    int column;
    const char* key;
    const char* message_part;
  };
  const Case cases[] = {
      {"setup = \"auto\"\n", 9, "xbus.setup",
       "'auto' is not valid; expected one of: configure, none"},
      {"setup = true\n", 9, "xbus.setup", "found a boolean"},
      {"out_endpoint = 16\n", 16, "xbus.out_endpoint", "expected an integer 0..15"},
      {"out_endpoint = 0x81\n", 16, "xbus.out_endpoint", "found 129"},
      {"out_endpoint = -1\n", 16, "xbus.out_endpoint", "expected an integer 0..15"},
      {"out_endpoint = \"2\"\n", 16, "xbus.out_endpoint", "found a string"},
      {"endpoint = 2\n", 1, "xbus.endpoint", "unknown key"},
  };
  for (const Case& c : cases) {
    const auto r = parse_xbus(c.keys);
    ASSERT_FALSE(r.profile) << c.keys;
    ASSERT_FALSE(r.errors.empty()) << c.keys;
    const ProfileError& e = r.errors[0];
    EXPECT_EQ(e.file, "dir/t.toml");
    EXPECT_EQ(e.line, 7) << e.to_string();
    EXPECT_EQ(e.column, c.column) << e.to_string();
    EXPECT_EQ(e.key, c.key) << e.to_string();
    EXPECT_NE(e.message.find(c.message_part), std::string::npos) << e.to_string();
  }
}

}  // namespace
}  // namespace demtrack::daemon
