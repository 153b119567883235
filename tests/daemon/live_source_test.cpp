// LiveSource against fake transports: attach/detach through unplug and
// replug, packets with their content, matching narrowed by serial and
// port, the permission hint logged once, a transport without a backend,
// HID report descriptors handed to attach.
#include "daemon/station/live_source.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <map>

#include "daemon/station/config_pipeline.hpp"
#include "live_test_support.hpp"

namespace demtrack::daemon {
namespace {

using test::config_from;
using test::Fakes;
using test::glove_spec;
using test::LockedBackend;
using test::Recorder;
using test::wait_for;
using test::xsens_spec;
using Action = SourceEvent::Action;

constexpr const char* kTwoDevices = R"(
[source]
kind = "live"

[[device]]
name = "right_glove"
profile = "5dt-ultra-14-right"
serial = "G1"

[[device]]
name = "right_hand_imu"
profile = "xsens-mti-usb"
serial = "03880001"
segment = "right_hand"
)";

std::unique_ptr<LiveSource> make_source(const DaemonConfig& config, LiveSourceOptions options) {
  std::string error;
  auto pc = to_pipeline_config(config, error);
  EXPECT_TRUE(pc) << error;
  if (!pc) return nullptr;
  auto s = LiveSource::create(config.devices, *pc, std::move(options), error);
  EXPECT_TRUE(s) << error;
  return s;
}

std::vector<Action> actions(const std::vector<SourceEvent>& events) {
  std::vector<Action> out;
  for (const auto& e : events)
    if (e.action != Action::none) out.push_back(e.action);
  return out;
}

TEST(LiveSource, TwoDevicesStreamThroughUnplugAndReplug) {
  Fakes fakes;
  const auto glove = glove_spec("G1");
  const std::string glove_id = fakes.hid->add(glove);
  const std::string imu_id = fakes.usb->add(xsens_spec("03880001"));
  LiveSourceOptions o;
  o.backend_factory = fakes.factory();
  auto src = make_source(config_from(kTwoDevices), o);
  ASSERT_TRUE(src);
  EXPECT_EQ(src->kind(), "live");
  EXPECT_TRUE(src->initial_attachments().empty());

  Recorder rec;
  src->start(rec, drivers::monotonic_ns());
  ASSERT_TRUE(
      wait_for([&] { return rec.packets_from(glove_id) >= 20 && rec.packets_from(imu_id) >= 20; }));
  // Attached under their stable ids before their first packet.
  const auto glove_events = rec.events_of("right_glove");
  ASSERT_FALSE(glove_events.empty());
  bool attached = false;
  for (const auto& e : glove_events) {
    if (e.action == Action::attach) {
      attached = true;
      EXPECT_EQ(e.device_id, glove_id);
      EXPECT_EQ(e.state, "open");
      EXPECT_EQ(e.reason, "opened");
      EXPECT_TRUE(e.report_descriptor.empty());  // the 5DT codec needs none
    }
  }
  EXPECT_TRUE(attached);
  EXPECT_EQ(rec.count("right_hand_imu", Action::attach), 1u);

  // Packets carry the device id and the encoder's bytes, in order.
  std::vector<Packet> from_glove;
  for (auto& p : rec.packets())
    if (p.device_id == glove_id) from_glove.push_back(p);
  ASSERT_GE(from_glove.size(), 5u);
  for (std::size_t i = 0; i < 5; ++i) {
    EXPECT_EQ(from_glove[i].seq, i);
    EXPECT_EQ(from_glove[i].bytes, glove.payload(i));
    EXPECT_EQ(from_glove[i].transport, Transport::hid);
  }

  // Unplug the glove: detached; the tracker keeps streaming.
  fakes.hid->unplug(glove_id);
  ASSERT_TRUE(wait_for([&] { return rec.count("right_glove", Action::detach) == 1; }));
  const std::size_t imu_before = rec.packets_from(imu_id);
  const std::size_t glove_before = rec.packets_from(glove_id);
  ASSERT_TRUE(wait_for([&] { return rec.packets_from(imu_id) >= imu_before + 20; }));
  EXPECT_EQ(rec.packets_from(glove_id), glove_before);
  EXPECT_EQ(rec.count("right_hand_imu", Action::detach), 0u);

  // Replug: attached again (reopened), its packets resume.
  fakes.hid->replug(glove_id);
  ASSERT_TRUE(wait_for([&] {
    return rec.count("right_glove", Action::attach) == 2 &&
           rec.packets_from(glove_id) >= glove_before + 10;
  }));
  const auto after = rec.events_of("right_glove");
  EXPECT_EQ(actions(after), (std::vector<Action>{Action::attach, Action::detach, Action::attach}));
  bool saw_gone = false, saw_reopened = false;
  for (const auto& e : after) {
    if (e.action == Action::detach) {
      EXPECT_EQ(e.state, "gone");
      EXPECT_EQ(e.device_id, glove_id);
      saw_gone = true;
    }
    if (e.action == Action::attach && e.reason.rfind("reopened", 0) == 0) saw_reopened = true;
  }
  EXPECT_TRUE(saw_gone);
  EXPECT_TRUE(saw_reopened);

  // Stop: both detached as "stopped", and nothing arrives afterwards.
  src->stop();
  const auto final_events = rec.events();
  const std::size_t packets_at_stop = rec.packets().size();
  for (const std::string slot : {"right_glove", "right_hand_imu"}) {
    const auto ev = rec.events_of(slot);
    ASSERT_FALSE(ev.empty());
    EXPECT_EQ(ev.back().state, "stopped");
    EXPECT_EQ(ev.back().action, Action::detach);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(30));
  EXPECT_EQ(rec.packets().size(), packets_at_stop);
  EXPECT_EQ(rec.events().size(), final_events.size());
  src->stop();  // idempotent
  const auto view = src->slots();
  ASSERT_EQ(view.size(), 2u);
  EXPECT_EQ(view[0].device_id, glove_id);
  EXPECT_EQ(view[0].stats.opens, 2u);
  EXPECT_EQ(view[1].stats.opens, 1u);
}

TEST(LiveSource, SerialAndPortNarrowTheProfileMatch) {
  Fakes fakes;
  fakes.hid->add(glove_spec("G1"));
  const std::string g2 = fakes.hid->add(glove_spec("G2"));
  fakes.usb->add(xsens_spec("03880011"));  // node 001:011
  const std::string imu12 = fakes.usb->add(xsens_spec("03880012"));
  const auto config = config_from(R"(
[source]
kind = "live"

[[device]]
name = "by_serial"
profile = "5dt-ultra-14-right"
serial = "G2"

[[device]]
name = "by_port"
profile = "xsens-mti-usb"
path = "001:012"
segment = "right_hand"
)");
  LiveSourceOptions o;
  o.backend_factory = fakes.factory();
  auto src = make_source(config, o);
  ASSERT_TRUE(src);
  const auto view = src->slots();
  ASSERT_EQ(view.size(), 2u);
  EXPECT_NE(view[0].matcher.find("serial"), std::string::npos) << view[0].matcher;
  EXPECT_NE(view[1].matcher.find("port=001:012"), std::string::npos) << view[1].matcher;
  Recorder rec;
  src->start(rec, drivers::monotonic_ns());
  ASSERT_TRUE(wait_for([&] {
    return rec.count("by_serial", Action::attach) == 1 && rec.count("by_port", Action::attach) == 1;
  }));
  for (const auto& e : rec.events()) {
    if (e.action != Action::attach) continue;
    EXPECT_EQ(e.device_id, e.slot == "by_serial" ? g2 : imu12);
  }
  src->stop();
}

TEST(LiveSource, PermissionFailureGivesTheHintLoggedOnce) {
  Fakes fakes;
  const std::string glove_id = fakes.hid->add(glove_spec("G1"));
  fakes.usb->add(xsens_spec("03880001"));
  auto locked = std::make_shared<LockedBackend>(fakes.hid);
  LiveSourceOptions o;
  o.backend_factory = [&](Transport t) -> std::shared_ptr<drivers::DeviceBackend> {
    if (t == Transport::hid) return locked;
    return fakes.usb;
  };
  o.state.backoff_initial = std::chrono::milliseconds(5);
  o.state.backoff_max = std::chrono::milliseconds(20);
  auto src = make_source(config_from(kTwoDevices), o);
  ASSERT_TRUE(src);
  test::LogCapture log;
  Recorder rec;
  src->start(rec, drivers::monotonic_ns());
  // Several back-off retries, all refused.
  ASSERT_TRUE(wait_for([&] { return locked->attempts.load() >= 5; }));
  std::vector<SourceEvent> refused;
  for (const auto& e : rec.events_of("right_glove"))
    if (e.error) refused.push_back(e);
  ASSERT_EQ(refused.size(), 1u);  // once, not per retry
  const SourceEvent& e = refused[0];
  EXPECT_EQ(e.state, "searching");
  EXPECT_EQ(e.action, Action::none);
  EXPECT_NE(e.reason.find("no permission to open /dev/hidraw-G1"), std::string::npos) << e.reason;
  EXPECT_NE(e.reason.find("device 'right_glove'"), std::string::npos) << e.reason;
  EXPECT_NE(e.reason.find("group 'demtrack'"), std::string::npos) << e.reason;
  EXPECT_NE(e.reason.find("sudo usermod -aG demtrack $USER"), std::string::npos) << e.reason;
  EXPECT_EQ(log.count(spdlog::level::err, "no permission to open /dev/hidraw-G1"), 1u);
  // The other device is not held up.
  EXPECT_TRUE(wait_for([&] { return rec.count("right_hand_imu", Action::attach) == 1; }));

  // Fixed (rules installed): the glove opens at the next retry.
  locked->locked.store(false);
  ASSERT_TRUE(wait_for([&] {
    return rec.count("right_glove", Action::attach) == 1 && rec.packets_from(glove_id) > 0;
  }));
  src->stop();
  EXPECT_EQ(log.count(spdlog::level::err, "no permission"), 1u);
}

TEST(LiveSource, TransportWithoutBackendIsReportedAndOthersRun) {
  Fakes fakes;
  const std::string glove_id = fakes.hid->add(glove_spec("G1"));
  LiveSourceOptions o;
  o.backend_factory = [&](Transport t) -> std::shared_ptr<drivers::DeviceBackend> {
    if (t == Transport::hid) return fakes.hid;
    return nullptr;  // as when libusb cannot initialise
  };
  auto src = make_source(config_from(kTwoDevices), o);
  ASSERT_TRUE(src);
  const auto view = src->slots();
  ASSERT_EQ(view.size(), 2u);
  EXPECT_TRUE(view[0].available);
  EXPECT_FALSE(view[1].available);
  Recorder rec;
  src->start(rec, drivers::monotonic_ns());
  const auto imu = rec.events_of("right_hand_imu");
  ASSERT_EQ(imu.size(), 1u);
  EXPECT_TRUE(imu[0].error);
  EXPECT_EQ(imu[0].state, "stopped");
  EXPECT_NE(imu[0].reason.find("usb backend unavailable"), std::string::npos) << imu[0].reason;
  EXPECT_TRUE(wait_for([&] { return rec.packets_from(glove_id) >= 5; }));
  src->stop();
}

TEST(LiveSource, HidSensorSlotGetsTheReportDescriptorAtAttach) {
  Fakes fakes;
  drivers::FakeDeviceSpec spec;
  spec.info.transport = Transport::hid;
  spec.info.vendor_id = 0x1234;
  spec.info.product_id = 0x5678;
  spec.info.serial = "S1";
  spec.info.path = "/dev/hidraw-S1";
  spec.info.usage_page = 0x0020;
  spec.info.usage = 0x0001;
  const std::string id = fakes.hid->add(spec);
  PipelineConfig pc;
  PipelineDevice d;
  d.slot = "chest_imu";
  d.profile = test::builtin_profile("hid-sensor-imu");
  pc.devices.push_back(d);
  LiveDeviceConfig cfg;
  cfg.slot = "chest_imu";
  cfg.profile = d.profile.name;
  cfg.match = d.profile.match;
  LiveSourceOptions o;
  o.backend_factory = fakes.factory();
  std::vector<std::string> asked;
  o.report_descriptor = [&](const drivers::DeviceInfo& info) {
    asked.push_back(info.id);
    return std::vector<std::uint8_t>{0x05, 0x20, 0x09, 0x01};
  };
  std::string error;
  auto src = LiveSource::create({cfg}, pc, o, error);
  ASSERT_TRUE(src) << error;
  Recorder rec;
  src->start(rec, drivers::monotonic_ns());
  ASSERT_TRUE(wait_for([&] { return rec.count("chest_imu", Action::attach) == 1; }));
  src->stop();
  for (const auto& e : rec.events_of("chest_imu")) {
    if (e.action == Action::attach) {
      EXPECT_EQ(e.device_id, id);
      EXPECT_EQ(e.report_descriptor, (std::vector<std::uint8_t>{0x05, 0x20, 0x09, 0x01}));
    }
  }
  EXPECT_EQ(asked, std::vector<std::string>{id});
}

TEST(LiveSource, RejectsADeviceWithoutPipelineSlot) {
  LiveDeviceConfig cfg;
  cfg.slot = "nowhere";
  std::string error;
  EXPECT_FALSE(LiveSource::create({cfg}, PipelineConfig{}, {}, error));
  EXPECT_NE(error.find("nowhere"), std::string::npos);
}

}  // namespace
}  // namespace demtrack::daemon
