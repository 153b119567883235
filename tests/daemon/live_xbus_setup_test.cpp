// LiveSource and the Xsens MTi start sequence on fake USB: a FakeMti
// (tests/daemon/live_test_support.hpp) answers the usb_out commands with
// an xbus::DeviceResponder and streams MTData2 only while it measures, in
// its current configuration. The tests wait on conditions with generous
// deadlines and assert on order and content, never on timing.
#include <gtest/gtest.h>

#include <algorithm>
#include <memory>

#include "daemon/station/config_pipeline.hpp"
#include "daemon/station/live_source.hpp"
#include "live_test_support.hpp"

namespace demtrack::daemon {
namespace {

using test::config_from;
using test::FakeMti;
using test::Fakes;
using test::Recorder;
using test::wait_for;
using test::xsens_spec;
using Action = SourceEvent::Action;
namespace mid = xbus::mid;

constexpr const char* kOneMti = R"(
[source]
kind = "live"

[[device]]
name = "right_hand_imu"
profile = "xsens-mti-usb"
serial = "03880001"
segment = "right_hand"
)";
constexpr const char* kSlot = "right_hand_imu";

const std::vector<std::uint8_t> kSequence = {mid::kGoToConfig, mid::kSetOutputConfiguration,
                                             mid::kGoToMeasurement};

std::unique_ptr<LiveSource> make_source(const DaemonConfig& config, LiveSourceOptions options) {
  std::string error;
  auto pc = to_pipeline_config(config, error);
  EXPECT_TRUE(pc) << error;
  if (!pc) return nullptr;
  auto s = LiveSource::create(config.devices, *pc, std::move(options), error);
  EXPECT_TRUE(s) << error;
  return s;
}

// The DataIDs of one MTData2 payload, in order (an empty vector when it
// is malformed).
std::vector<std::uint16_t> data_ids(const std::vector<std::uint8_t>& payload) {
  std::vector<std::uint16_t> ids;
  std::size_t i = 0;
  while (i + 3 <= payload.size()) {
    ids.push_back(static_cast<std::uint16_t>(payload[i] << 8 | payload[i + 1]));
    i += 3 + payload[i + 2];
  }
  if (i != payload.size()) return {};
  return ids;
}

std::vector<std::uint16_t> data_ids(const xbus::OutputConfiguration& c) {
  std::vector<std::uint16_t> ids;
  for (const auto& item : c.items) ids.push_back(item.data_id());
  return ids;
}

// Every Xbus message in the packets that reached the station, in order.
std::vector<xbus::Message> messages_of(const std::vector<Packet>& packets) {
  DecodeErrors errors;
  xbus::StreamReassembler r(errors);
  std::vector<xbus::Message> out;
  xbus::Message m;
  for (const auto& p : packets) {
    r.feed(p.bytes);
    while (r.next(m)) out.push_back(m);
  }
  EXPECT_EQ(errors.total(), 0u) << errors.last_message();
  return out;
}

std::size_t index_of(const std::vector<SourceEvent>& events,
                     const std::function<bool(const SourceEvent&)>& pred) {
  const auto it = std::find_if(events.begin(), events.end(), pred);
  return static_cast<std::size_t>(it - events.begin());
}

LiveSource::SlotView slot_view(const LiveSource& src) { return src.slots().at(0); }

TEST(LiveXbusSetup, AUnitMeasuringInAnotherConfigurationIsConfiguredThenAttached) {
  Fakes fakes;
  auto mti = std::make_shared<FakeMti>(test::mt_manager_configuration(), /*measuring=*/true);
  const std::string id = fakes.usb->add(xsens_spec("03880001", std::chrono::milliseconds(2), mti));
  LiveSourceOptions o;
  o.backend_factory = fakes.factory();
  auto src = make_source(config_from(kOneMti), o);
  ASSERT_TRUE(src);
  EXPECT_TRUE(slot_view(*src).needs_setup);
  EXPECT_EQ(slot_view(*src).setup_state, "idle");

  Recorder rec;
  src->start(rec, drivers::monotonic_ns());
  ASSERT_TRUE(wait_for(
      [&] { return rec.count(kSlot, Action::attach) == 1 && rec.packets_from(id) >= 20; }));
  EXPECT_EQ(slot_view(*src).setup_state, "measuring");
  src->stop();

  // The host's commands, in order, and the unit now has the profile's outputs.
  EXPECT_EQ(mti->mids(), kSequence);
  {
    std::lock_guard lock(mti->mutex);
    EXPECT_EQ(mti->responder.configuration(), test::mti_profile_configuration());
    EXPECT_TRUE(mti->responder.measuring());
  }
  const auto written = fakes.usb->written(id);
  ASSERT_EQ(written.size(), 3u);
  for (const auto& w : written) {
    EXPECT_EQ(w.request, drivers::Request::usb_out);
    EXPECT_EQ(w.endpoint, 0);  // the profile's default: the interface's OUT endpoint
  }

  // "configuring" when it opened, then attached once measuring.
  const auto events = rec.events_of(kSlot);
  const std::size_t configuring = index_of(events, [](const SourceEvent& e) {
    return e.state == "configuring" && e.reason == "opened; xbus setup: configuring";
  });
  const std::size_t attach =
      index_of(events, [](const SourceEvent& e) { return e.action == Action::attach; });
  ASSERT_LT(configuring, events.size());
  ASSERT_LT(attach, events.size());
  EXPECT_LT(configuring, attach);
  EXPECT_EQ(events[configuring].action, Action::none);
  EXPECT_EQ(events[configuring].device_id, id);
  EXPECT_FALSE(events[configuring].error);
  EXPECT_EQ(events[attach].device_id, id);
  EXPECT_EQ(events[attach].reason, "xbus setup: measuring, 8 outputs configured");
  EXPECT_EQ(events[attach].state, "streaming");
  for (std::size_t i = 0; i < attach; ++i) {
    EXPECT_NE(events[i].state, "streaming") << i << ": " << events[i].reason;
    EXPECT_FALSE(events[i].error) << events[i].reason;
  }

  // No MTData2 of the old configuration reached the station: the first
  // packet holds the GoToMeasurementAck, every MTData2 has the profile's
  // layout.
  const auto packets = rec.packets();
  ASSERT_FALSE(packets.empty());
  const auto ack = xbus::encode(xbus::Message{xbus::kMasterBusId, mid::kGoToMeasurementAck, {}});
  ASSERT_GE(packets[0].bytes.size(), ack.size());
  EXPECT_TRUE(std::equal(ack.begin(), ack.end(), packets[0].bytes.begin()));
  std::size_t mtdata2 = 0;
  for (const auto& m : messages_of(packets)) {
    if (m.mid != mid::kMtData2) continue;
    ++mtdata2;
    EXPECT_EQ(data_ids(m.data), data_ids(test::mti_profile_configuration()))
        << "MTData2 #" << mtdata2;
  }
  EXPECT_GE(mtdata2, 19u);
  // Whatever old-configuration MTData2 the unit sent after the open and
  // before its GoToConfigAck, the setup took (and counted).
  const auto view = slot_view(*src);
  EXPECT_EQ(view.setup.sequences, 1u);
  EXPECT_EQ(view.setup.failures, 0u);
  EXPECT_EQ(view.setup.commands_written, 3u);
  EXPECT_GE(view.setup.dropped_packets, 2u);  // at least GoToConfigAck and the echo
  EXPECT_LE(view.setup.ignored_mtdata2, mti->unconfigured_mtdata2());
  // Everything the unit sent in the new configuration, from its first
  // MTData2 on, reached the station.
  std::optional<std::uint64_t> first;
  {
    std::lock_guard lock(mti->mutex);
    first = mti->first_measured_n;
  }
  ASSERT_TRUE(first);
  EXPECT_EQ(mtdata2, fakes.usb->produced(id) - *first);
}

TEST(LiveXbusSetup, AUnitInConfigModeIsStartedThenAttached) {
  Fakes fakes;
  auto mti = std::make_shared<FakeMti>(xbus::OutputConfiguration{}, /*measuring=*/false);
  const std::string id = fakes.usb->add(xsens_spec("03880001", std::chrono::milliseconds(2), mti));
  LiveSourceOptions o;
  o.backend_factory = fakes.factory();
  auto src = make_source(config_from(kOneMti), o);
  ASSERT_TRUE(src);
  Recorder rec;
  src->start(rec, drivers::monotonic_ns());
  ASSERT_TRUE(wait_for(
      [&] { return rec.count(kSlot, Action::attach) == 1 && rec.packets_from(id) >= 10; }));
  src->stop();
  EXPECT_EQ(mti->mids(), kSequence);
  EXPECT_EQ(mti->unconfigured_mtdata2(), 0u);  // quiet until measuring
  const auto view = slot_view(*src);
  EXPECT_EQ(view.setup.ignored_mtdata2, 0u);
  for (const auto& m : messages_of(rec.packets())) {
    if (m.mid == mid::kMtData2) {
      EXPECT_EQ(data_ids(m.data), data_ids(test::mti_profile_configuration()));
    }
  }
}

TEST(LiveXbusSetup, AUnitThatRefusesIsReportedOnceRetriedAndNeverAttached) {
  Fakes fakes;
  auto mti = std::make_shared<FakeMti>(test::mt_manager_configuration(), /*measuring=*/true);
  mti->before_answer = [](const xbus::Message& m, xbus::DeviceResponder& r) {
    if (m.mid == mid::kSetOutputConfiguration)
      r.fail_next(mid::kSetOutputConfiguration, xbus::error_code::kInvalidParameter);
  };
  const std::string id = fakes.usb->add(xsens_spec("03880001", std::chrono::milliseconds(2), mti));
  LiveSourceOptions o;
  o.backend_factory = fakes.factory();
  o.xbus_setup.retry_initial = std::chrono::milliseconds(5);
  o.xbus_setup.retry_max = std::chrono::milliseconds(20);
  auto src = make_source(config_from(kOneMti), o);
  ASSERT_TRUE(src);
  Recorder rec;
  src->start(rec, drivers::monotonic_ns());
  ASSERT_TRUE(wait_for([&] { return slot_view(*src).setup.failures >= 4; }));
  src->stop();

  const auto view = slot_view(*src);
  EXPECT_GE(view.setup.sequences, 4u);
  EXPECT_GE(view.setup.sequences, view.setup.failures);
  EXPECT_LE(view.setup.sequences, view.setup.failures + 1);
  const auto mids = mti->mids();
  EXPECT_GE(std::count(mids.begin(), mids.end(), mid::kGoToConfig), 4);
  EXPECT_EQ(std::count(mids.begin(), mids.end(), mid::kGoToMeasurement), 0);

  const auto events = rec.events_of(kSlot);
  std::vector<SourceEvent> errors;
  for (const auto& e : events)
    if (e.error) errors.push_back(e);
  ASSERT_EQ(errors.size(), 1u);  // the same refusal, once
  EXPECT_EQ(errors[0].state, "setup_failed");
  EXPECT_EQ(errors[0].action, Action::none);
  EXPECT_EQ(errors[0].device_id, id);
  EXPECT_EQ(errors[0].reason,
            "xbus setup: device error 0x21 (invalid parameter) in reply to "
            "SetOutputConfiguration (0xc0)");
  EXPECT_EQ(rec.count(kSlot, Action::attach), 0u);
  EXPECT_EQ(rec.count(kSlot, Action::detach), 0u);
  EXPECT_EQ(rec.packets_from(id), 0u);  // none of its data is used
  // Connection events while it is refused say so, not "streaming".
  for (const auto& e : events) {
    if (e.state == "stopped") continue;
    EXPECT_NE(e.state, "streaming") << e.reason;
  }
}

TEST(LiveXbusSetup, UnplugDuringTheSetupRestartsItOnTheNextOpen) {
  Fakes fakes;
  auto mti = std::make_shared<FakeMti>(test::mt_manager_configuration(), /*measuring=*/true);
  mti->silent = true;  // GoToConfig lost: the setup keeps waiting
  const std::string id = fakes.usb->add(xsens_spec("03880001", std::chrono::milliseconds(2), mti));
  LiveSourceOptions o;
  o.backend_factory = fakes.factory();
  o.state.backoff_initial = std::chrono::milliseconds(5);
  o.state.backoff_max = std::chrono::milliseconds(20);
  o.xbus_setup.configurator.reply_timeout_ns = 60'000'000'000;  // no resend in this test
  auto src = make_source(config_from(kOneMti), o);
  ASSERT_TRUE(src);
  Recorder rec;
  src->start(rec, drivers::monotonic_ns());
  ASSERT_TRUE(wait_for([&] {
    return mti->mids().size() == 1 && slot_view(*src).setup_state == "running" &&
           fakes.usb->produced(id) >= 10;
  }));
  fakes.usb->unplug(id);
  ASSERT_TRUE(wait_for([&] {
    for (const auto& e : rec.events_of(kSlot))
      if (e.state == "gone") return true;
    return false;
  }));
  EXPECT_TRUE(wait_for([&] { return slot_view(*src).setup_state == "idle"; }));
  EXPECT_EQ(rec.count(kSlot, Action::detach), 0u);  // never attached
  EXPECT_EQ(rec.packets_from(id), 0u);

  // Back, and answering: a fresh sequence from GoToConfig, then attached.
  {
    std::lock_guard lock(mti->mutex);
    mti->silent = false;
  }
  fakes.usb->replug(id);
  ASSERT_TRUE(wait_for(
      [&] { return rec.count(kSlot, Action::attach) == 1 && rec.packets_from(id) >= 10; }));
  src->stop();
  EXPECT_EQ(mti->mids(),
            (std::vector<std::uint8_t>{mid::kGoToConfig, mid::kGoToConfig,
                                       mid::kSetOutputConfiguration, mid::kGoToMeasurement}));
  const auto view = slot_view(*src);
  EXPECT_EQ(view.setup.sequences, 2u);
  EXPECT_EQ(view.setup.failures, 0u);
  EXPECT_EQ(view.stats.opens, 2u);
  const auto events = rec.events_of(kSlot);
  std::size_t configuring = 0;
  for (const auto& e : events)
    if (e.state == "configuring" && e.reason.find("xbus setup: configuring") != std::string::npos)
      ++configuring;
  EXPECT_EQ(configuring, 2u);  // opened, reopened
  // Only data of the configured session reached the station.
  for (const auto& m : messages_of(rec.packets())) {
    if (m.mid == mid::kMtData2) {
      EXPECT_EQ(data_ids(m.data), data_ids(test::mti_profile_configuration()));
    }
  }
}

TEST(LiveXbusSetup, SetupNoneAttachesAtOpenAndWritesNothing) {
  Fakes fakes;
  auto mti = std::make_shared<FakeMti>(test::mti_profile_configuration(), /*measuring=*/true);
  const std::string id = fakes.usb->add(xsens_spec("03880001", std::chrono::milliseconds(2), mti));
  PipelineConfig pc;
  PipelineDevice d;
  d.slot = kSlot;
  d.profile = test::builtin_profile("xsens-mti-usb");
  d.profile.xbus->setup = XbusSetup::none;
  pc.devices.push_back(d);
  LiveDeviceConfig cfg;
  cfg.slot = kSlot;
  cfg.profile = d.profile.name;
  cfg.match = d.profile.match;
  LiveSourceOptions o;
  o.backend_factory = fakes.factory();
  std::string error;
  auto src = LiveSource::create({cfg}, pc, o, error);
  ASSERT_TRUE(src) << error;
  EXPECT_FALSE(slot_view(*src).needs_setup);
  Recorder rec;
  src->start(rec, drivers::monotonic_ns());
  ASSERT_TRUE(wait_for([&] { return rec.packets_from(id) >= 10; }));
  src->stop();
  EXPECT_TRUE(fakes.usb->written(id).empty());
  EXPECT_TRUE(mti->mids().empty());
  const auto events = rec.events_of(kSlot);
  const std::size_t attach =
      index_of(events, [](const SourceEvent& e) { return e.action == Action::attach; });
  ASSERT_LT(attach, events.size());
  EXPECT_EQ(events[attach].state, "open");
  EXPECT_EQ(events[attach].reason, "opened");
  EXPECT_EQ(rec.count(kSlot, Action::attach), 1u);
  for (const auto& e : events) EXPECT_NE(e.state, "configuring");
}

}  // namespace
}  // namespace demtrack::daemon
