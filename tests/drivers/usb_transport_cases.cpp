// The USB transport (libusb) against a testbed (usb_testbed.hpp):
// enumeration by serial, claim and endpoint discovery, bulk streaming in
// order, bulk OUT and vendor control transfers, removal and re-adding with
// nothing duplicated, a hotplug storm, the watchdog, hotplug. Linked into
// the umockdev tier and the virtual-kernel tier.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <string>

#include "drivers/acceptor.hpp"
#include "drivers/connection.hpp"
#include "drivers/usb_transport.hpp"
#include "tests/drivers/connection_test_support.hpp"
#include "tests/drivers/process_resources.hpp"
#include "tests/drivers/usb_testbed.hpp"

namespace demtrack::drivers::test_support {
namespace {

constexpr const char* kMtiId = "usb:2639:0017:sn=00A1:if0";

// Bulk IN transfers {0xFA, 0xFF, n} for n in [first, first + count).
std::vector<Bytes> mti_packets(std::uint8_t first, std::uint8_t count) {
  std::vector<Bytes> out;
  for (std::uint8_t i = 0; i < count; ++i) out.push_back({0xFA, 0xFF, std::uint8_t(first + i)});
  return out;
}

// The host lists the device (on the kernel: once udev told libusb).
bool listed(UsbBackend& be) {
  const auto devs = be.enumerate();
  return std::any_of(devs.begin(), devs.end(), [](const auto& d) { return d.serial == "00A1"; });
}

DeviceBackend::OpenResult open_mti(UsbBackend& be) {
  if (!eventually([&] { return listed(be); })) return {};
  return be.open(*pick(be.enumerate(), {accept_serial("00A1"), 0}));
}

ConnectionOptions imu_options(const UsbTestbed& tb) {
  return tb.options("imu-00A1", {accept_serial("00A1"), 0});
}

TEST_P(UsbTransport, EnumeratesBySerialWithIdPathAndStrings) {
  EmulatedUsb& dev = tb().add("00A1");
  auto be = UsbBackend::create();
  ASSERT_TRUE(be->ok()) << be->init_error()->message;
  ASSERT_TRUE(eventually([&] { return listed(*be); }));
  auto d = pick(be->enumerate(), {accept_serial("00A1"), 0});
  ASSERT_TRUE(d);
  EXPECT_EQ(d->id, kMtiId);
  EXPECT_EQ(d->vendor_id, kMtiVid);
  EXPECT_EQ(d->product_id, kMtiPid);
  EXPECT_EQ(d->manufacturer, "Xsens");
  EXPECT_EQ(d->product, "MTi-G-700");
  EXPECT_EQ(d->interface_number, 0);
  EXPECT_EQ(d->bus_path, dev.bus_path());
  EXPECT_EQ(d->path, dev.path());
}

TEST_P(UsbTransport, ClaimsDiscoversBulkEndpointsAndStreamsInOrder) {
  EmulatedUsb& dev = tb().add("00A1");
  auto be = UsbBackend::create();
  auto opened = open_mti(*be);
  ASSERT_TRUE(opened.channel) << (opened.error ? opened.error->message : "never listed");
  auto* ch = dynamic_cast<UsbChannel*>(opened.channel.get());
  ASSERT_NE(ch, nullptr);
  const auto& ins = ch->in_endpoints();
  const auto bulk_in =
      std::find_if(ins.begin(), ins.end(), [](const UsbEndpoint& e) { return e.type == 2; });
  ASSERT_NE(bulk_in, ins.end());
  EXPECT_EQ(bulk_in->address & 0x80, 0x80);
  EXPECT_EQ(bulk_in->max_packet, tb().bulk_max_packet());
  ASSERT_EQ(ch->out_endpoints().size(), 1U);
  EXPECT_EQ(ch->out_endpoints()[0].address & 0x80, 0);
  EXPECT_EQ(ch->out_endpoints()[0].type, 2);

  dev.send_bulk_in(mti_packets(0, 100));
  std::vector<Packet> got;
  const auto guard = std::chrono::steady_clock::now() + 20s;
  while (got.size() < 100 && std::chrono::steady_clock::now() < guard) {
    auto r = ch->read(20ms);
    ASSERT_NE(r.status, ReadStatus::gone) << (r.error ? r.error->message : "");
    if (r.status == ReadStatus::packet) got.push_back(std::move(r.packet));
  }
  ASSERT_EQ(got.size(), 100U);
  for (std::size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(got[i].kind, PacketKind::usb_in);
    EXPECT_EQ(got[i].transport, Transport::usb);
    EXPECT_EQ(got[i].endpoint, bulk_in->address);
    ASSERT_EQ(got[i].bytes.size(), 3U);
    EXPECT_EQ(got[i].bytes[2], i);  // bulk order kept
  }
}

TEST_P(UsbTransport, BulkOutAndControlTransfers) {
  EmulatedUsb& dev = tb().add("00A1");
  auto be = UsbBackend::create();
  auto opened = open_mti(*be);
  ASSERT_TRUE(opened.channel) << (opened.error ? opened.error->message : "never listed");

  auto bulk_out = dev.next_bulk_out();
  OutMessage out;
  out.request = Request::usb_out;
  out.data = {0xFA, 0xFF, 0x30, 0x00, 0xD1};  // Xbus GoToConfig
  auto w = opened.channel->write(out);
  ASSERT_TRUE(w.ok()) << w.error->message;
  EXPECT_EQ(w.transferred, 5U);
  EXPECT_EQ(bulk_out.get(), out.data);

  OutMessage ctl_in;
  ctl_in.request = Request::usb_control;
  ctl_in.bm_request_type = 0xC0;  // vendor, device-to-host
  ctl_in.b_request = 0x01;
  ctl_in.length = 16;
  auto c = opened.channel->write(ctl_in);
  ASSERT_TRUE(c.ok()) << c.error->message;
  EXPECT_EQ(std::string(c.data.begin(), c.data.end()), "00A1");

  OutMessage ctl_out;
  ctl_out.request = Request::usb_control;
  ctl_out.bm_request_type = 0x40;
  ctl_out.b_request = 0x02;
  ctl_out.w_value = 0x1234;
  ctl_out.data = {9, 8, 7};
  auto co = opened.channel->write(ctl_out);
  ASSERT_TRUE(co.ok()) << co.error->message;

  // A request the device does not know is stalled: a specific error.
  OutMessage unknown = ctl_in;
  unknown.b_request = 0x7F;
  EXPECT_FALSE(opened.channel->write(unknown).ok());

  OutMessage bad;
  bad.request = Request::usb_out;
  bad.endpoint = 0x05;
  EXPECT_EQ(opened.channel->write(bad).error->kind, ErrorKind::invalid_argument);

  ASSERT_TRUE(eventually([&] { return !dev.control_out().empty(); }, 5s));
  const auto rec = dev.control_out()[0];
  ASSERT_EQ(rec.size(), 11U);
  EXPECT_EQ(rec[0], 0x40);
  EXPECT_EQ(rec[1], 0x02);
  EXPECT_EQ(rec[2], 0x34);
  EXPECT_EQ(rec[3], 0x12);
  EXPECT_EQ(rec[8], 9);
}

TEST_P(UsbTransport, RemovalMidStreamThenReaddingReopensWithNothingDuplicated) {
  EmulatedUsb& dev = tb().add("00A1");
  auto be = UsbBackend::create();
  ASSERT_TRUE(eventually([&] { return listed(*be); }));
  EventLog log;
  Connection c(be, imu_options(tb()), log.callback());
  c.start();
  ASSERT_TRUE(eventually([&] { return c.stats().opens == 1; })) << log.dump();
  dev.send_bulk_in(mti_packets(0, 10));
  auto first = drain(c, 10);
  ASSERT_EQ(first.size(), 10U);
  const std::uint64_t hotplug_before = be->hotplug_events();

  dev.unplug();
  ASSERT_TRUE(eventually([&] { return log.reached(ConnectionState::gone); })) << log.dump();
  dev.replug();
  ASSERT_TRUE(eventually([&] { return c.stats().opens == 2; })) << log.dump();
  dev.send_bulk_in(mti_packets(10, 10));
  auto second = drain(c, 10);
  c.stop();
  ASSERT_EQ(second.size(), 10U);
  for (std::size_t i = 0; i < 10; ++i) {
    EXPECT_EQ(second[i].seq, 10 + i);
    EXPECT_EQ(second[i].bytes.at(2), 10 + i);
    EXPECT_EQ(second[i].device_id, kMtiId);  // the serial keeps its identity
  }
  EXPECT_TRUE(log.saw(TransitionCause::reopened)) << log.dump();
  EXPECT_TRUE(log.saw_removal()) << log.dump();
  // Departure and arrival came through libusb hotplug (udev's monitor).
  EXPECT_GE(be->hotplug_events(), hotplug_before + 2);
}

// The tracker unplugged and plugged back 100 times (storm_cycles(): fewer
// where each replug is a slow full enumeration), at a new address each
// time: every cycle is seen as a removal, reopens under the same stable id
// and reaches `streaming` with the next transfer (seq counting on); after
// the storm the process holds as many fds and threads as before it
// (libusb's event thread and the reader included), in the same phase.
TEST_P(UsbTransport, HotplugStormKeepsTheIdAndLeaksNoFdOrThread) {
  const std::size_t cycles = storm_cycles(tb());  // 100 where a cycle is cheap
  EmulatedUsb& dev = tb().add("00A1");
  auto be = UsbBackend::create();
  ASSERT_TRUE(eventually([&] { return listed(*be); }));
  EventLog log;
  Connection c(be, imu_options(tb()), log.callback());
  const auto t0 = std::chrono::steady_clock::now();
  c.start();
  // Cycle n: the (n+1)-th open, then one transfer through to the queue.
  std::uint64_t opens_before = 0;  // before this cycle's unplug
  const auto stream_once = [&](std::size_t n) {
    ASSERT_TRUE(eventually([&] { return connected(c) && c.stats().opens > opens_before; }))
        << "cycle " << n << ": not reopened\n"
        << log.dump();
    dev.send_bulk_in(mti_packets(static_cast<std::uint8_t>(n), 1));
    const auto got = drain(c, 1);
    ASSERT_EQ(got.size(), 1U) << "cycle " << n << ": no transfer\n" << log.dump();
    EXPECT_EQ(got[0].seq, n) << "cycle " << n;
    EXPECT_EQ(got[0].bytes.at(2), static_cast<std::uint8_t>(n)) << "cycle " << n;
    EXPECT_EQ(got[0].device_id, kMtiId) << "cycle " << n;
    // The packet is queued after its transition was reported: this open
    // has reached `streaming` (the watchdog may call it stalled since).
    EXPECT_EQ(log.count(TransitionCause::first_packet), n + 1) << "cycle " << n;
  };
  stream_once(0);
  if (HasFatalFailure()) return;
  const HarnessFds harness = [this] { return tb().harness_fds(); };
  const ProcessResources before = settled_process_resources(harness);
  const auto fds_before = open_fd_targets();
  // Where a cycle's time goes (for the figures printed below, not asserted).
  StormPhases phases;
  for (std::size_t n = 1; n <= cycles; ++n) {
    const std::int64_t t0_ns = monotonic_ns();
    // A loss may come twice: a reader that sees the failed read before the
    // node is gone can reopen the device once more on its way out.
    const std::size_t losses_before = log.losses();
    opens_before = c.stats().opens;
    dev.unplug();
    ASSERT_TRUE(eventually([&] { return log.losses() > losses_before; }))
        << "cycle " << n << ": the removal was not seen (state " << to_string(c.state()) << ", "
        << c.stats().packets << " packets)\n"
        << log.dump();
    const std::int64_t t1_ns = monotonic_ns();
    dev.replug();
    const std::int64_t t2_ns = monotonic_ns();
    stream_once(n);
    if (HasFatalFailure()) return;
    phases.add(t0_ns, t1_ns, t2_ns, monotonic_ns());
  }
  const ProcessResources after = settled_process_resources(harness);
  const auto fds_after = open_fd_targets();
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  c.stop();
  const std::int64_t settle_from_ns = monotonic_ns();
  tb().settle();
  const double settle_s = static_cast<double>(monotonic_ns() - settle_from_ns) * 1e-9;
  std::printf(
      "hotplug storm (%s): %zu cycles in %.1f s; before: %zu fds, %zu threads; after: %zu fds, "
      "%zu threads (not counting the testbed's own fds: %zu before, %zu after)\n",
      GetParam().name.c_str(), cycles, seconds, before.fds, before.threads, after.fds,
      after.threads, before.harness_fds, after.harness_fds);
  std::printf("hotplug storm (%s): per cycle %s; settled in %.1f s after it; %llu opens\n",
              GetParam().name.c_str(), phases.summary().c_str(), settle_s,
              static_cast<unsigned long long>(c.stats().opens));
  RecordProperty("storm_cycles", static_cast<int>(cycles));
  EXPECT_EQ(after, before) << "fds or threads left behind by " << cycles
                           << " unplugs; fds changed: " << fd_target_changes(fds_before, fds_after);
  // Every cycle streamed once; reopens of a device on its way out add
  // opens and removals, never packets.
  EXPECT_EQ(log.count(TransitionCause::first_packet), cycles + 1);
  EXPECT_GE(log.count(TransitionCause::removed), cycles) << log.dump();
  EXPECT_EQ(log.count(TransitionCause::reopened) + 1, c.stats().opens);
  EXPECT_EQ(log.count(TransitionCause::read_failed), 0U) << log.dump();
  EXPECT_GE(c.stats().opens, cycles + 1);
}

TEST_P(UsbTransport, StalledStreamTriggersWatchdogAndRecovers) {
  EmulatedUsb& dev = tb().add("00A1");
  auto be = UsbBackend::create();
  ASSERT_TRUE(eventually([&] { return listed(*be); }));
  EventLog log;
  auto opts = imu_options(tb());
  opts.state.stall_after = tb().short_watchdog();
  Connection c(be, opts, log.callback());
  c.start();
  ASSERT_TRUE(eventually([&] { return c.stats().opens == 1; })) << log.dump();
  dev.send_bulk_in(mti_packets(1, 1));
  ASSERT_EQ(drain(c, 1).size(), 1U);
  ASSERT_TRUE(eventually([&] { return c.state() == ConnectionState::stalled; })) << log.dump();
  dev.send_bulk_in(mti_packets(2, 1));
  ASSERT_EQ(drain(c, 1).size(), 1U);
  c.stop();
  EXPECT_TRUE(log.stalled_then_recovered()) << log.dump();
}

TEST_P(UsbTransport, HotplugArrivalAndDepartureWakeSubscribers) {
  EmulatedUsb& dev = tb().add("00A1");
  auto be = UsbBackend::create();
  std::atomic<int> kicks{0};
  const auto token = be->subscribe_hotplug([&] { ++kicks; });
  ASSERT_NE(token, 0U) << "libusb reports no hotplug capability";
  dev.unplug();
  ASSERT_TRUE(eventually([&] { return be->hotplug_events() >= 1; }))
      << "no departure event (is udevd running?)";
  dev.replug();
  ASSERT_TRUE(eventually([&] { return be->hotplug_events() >= 2; })) << "no arrival event";
  EXPECT_GE(kicks.load(), 2);
  be->unsubscribe_hotplug(token);
}

}  // namespace
}  // namespace demtrack::drivers::test_support
