// The HID transport (hidapi on hidraw) against a testbed (hid_testbed.hpp):
// two identical gloves told apart by serial, report descriptor, output and
// feature reports, streams, malformed reports, removal and re-adding, a
// hotplug storm, the watchdog. Linked into the umockdev tier and the
// virtual-kernel tier.
#include <chrono>
#include <cstdio>
#include <map>
#include <string>

#include "drivers/acceptor.hpp"
#include "drivers/connection.hpp"
#include "drivers/hid_transport.hpp"
#include "tests/drivers/connection_test_support.hpp"
#include "tests/drivers/hid_testbed.hpp"
#include "tests/drivers/process_resources.hpp"

namespace demtrack::drivers::test_support {
namespace {

const Bytes kFeature3 = {0x03, 0x10, 0x20, 0x30, 0x40};

HidDeviceSpec glove(std::string serial, std::string port) {
  HidDeviceSpec s;
  s.serial = std::move(serial);
  s.port = std::move(port);
  s.features[3] = kFeature3;
  return s;
}

Bytes report(std::uint8_t n) { return {0x01, n, 2, 3, 4, 5, 6, 7, 8}; }

// make_device_id(): ":if0" only where a USB interface is above hidraw.
std::string glove_id(const HidTestbed& tb, const std::string& serial) {
  return "hid:5d70:0011:sn=" + serial + (tb.behind_usb_interface() ? ":if0" : "");
}

TEST_P(HidTransport, EnumeratesTwoIdenticalGlovesWithSerialUsageAndStrings) {
  EmulatedHid& a1 = tb().add(glove("A1", "1-2"));
  EmulatedHid& b2 = tb().add(glove("B2", "1-3"));
  HidBackend be(HidOptions{}, kDg5Vid, kDg5Pid);
  auto devs = be.enumerate();
  ASSERT_EQ(devs.size(), 2U);
  std::map<std::string, DeviceInfo> by_serial;
  for (auto& d : devs) by_serial[d.serial] = d;
  ASSERT_TRUE(by_serial.count("A1"));
  ASSERT_TRUE(by_serial.count("B2"));
  const auto& a = by_serial["A1"];
  EXPECT_EQ(a.vendor_id, kDg5Vid);
  EXPECT_EQ(a.product_id, kDg5Pid);
  EXPECT_EQ(a.path, a1.node());
  EXPECT_EQ(by_serial["B2"].path, b2.node());
  EXPECT_EQ(a.usage_page, 0xFF00);
  EXPECT_EQ(a.usage, 0x0001);
  EXPECT_EQ(a.product, kDg5Product);
  if (tb().behind_usb_interface()) {
    EXPECT_EQ(a.interface_number, 0);
    EXPECT_EQ(a.manufacturer, "5DT");
  } else {
    // Without a USB parent: no interface number, no manufacturer string.
    EXPECT_EQ(a.interface_number, -1);
    EXPECT_EQ(a.manufacturer, "");
  }
  EXPECT_EQ(a.id, glove_id(tb(), "A1"));
  EXPECT_EQ(a.identity, IdentitySource::serial);
  EXPECT_NE(by_serial["B2"].id, a.id);

  auto b = pick(devs, {accept_vid_pid(kDg5Vid, kDg5Pid) & accept_serial("B2"), 0});
  ASSERT_TRUE(b);
  EXPECT_EQ(b->path, b2.node());
  auto second = pick(devs, {accept_usage(0xFF00, 0x01), 1});
  ASSERT_TRUE(second);
  EXPECT_EQ(second->serial, "B2");
}

TEST_P(HidTransport, ReportDescriptorOutputAndFeatureReports) {
  EmulatedHid& dev = tb().add(glove("A1", "1-2"));
  HidBackend be(HidOptions{}, kDg5Vid, kDg5Pid);
  auto devs = be.enumerate();
  ASSERT_EQ(devs.size(), 1U);
  auto opened = be.open(devs[0]);
  ASSERT_TRUE(opened.channel) << (opened.error ? opened.error->message : "");
  auto* ch = dynamic_cast<HidChannel*>(opened.channel.get());
  ASSERT_NE(ch, nullptr);

  auto desc = ch->report_descriptor();
  ASSERT_FALSE(desc.error) << desc.error->message;
  EXPECT_EQ(desc.bytes, dg5_report_descriptor());

  OutMessage out;
  out.request = Request::hid_output;
  out.data = {0x02, 0xAA, 0xBB, 0xCC, 0xDD};
  auto w = ch->write(out);
  ASSERT_TRUE(w.ok()) << w.error->message;
  EXPECT_EQ(w.transferred, 5U);

  OutMessage set;
  set.request = Request::hid_set_feature;
  set.data = {0x03, 1, 2, 3, 4};
  auto s = ch->write(set);
  ASSERT_TRUE(s.ok()) << s.error->message;

  OutMessage get;
  get.request = Request::hid_get_feature;
  get.data = {0x03};
  get.length = 5;
  auto g = ch->write(get);
  ASSERT_TRUE(g.ok()) << g.error->message;
  EXPECT_EQ(g.data, kFeature3);

  OutMessage empty;
  empty.request = Request::hid_output;
  EXPECT_EQ(ch->write(empty).error->kind, ErrorKind::invalid_argument);

  // The kernel hands output reports to the device asynchronously.
  ASSERT_TRUE(eventually([&] { return !dev.outputs().empty(); }, 5s));
  ASSERT_EQ(dev.outputs().size(), 1U);
  EXPECT_EQ(dev.outputs()[0], out.data);
  ASSERT_EQ(dev.feature_sets().size(), 1U);
  EXPECT_EQ(dev.feature_sets()[0], set.data);
}

TEST_P(HidTransport, SysfsReportDescriptorFallback) {
  EmulatedHid& dev = tb().add(glove("A1", "1-2"));
  // A node path that cannot be opened makes the reader use sysfs.
  const std::string node = dev.node();
  auto d = read_hid_report_descriptor("/nonexistent/" + node.substr(node.rfind('/') + 1));
  ASSERT_FALSE(d.error) << d.error->message;
  EXPECT_EQ(d.bytes, dg5_report_descriptor());
  auto missing = read_hid_report_descriptor("/dev/hidraw97");
  ASSERT_TRUE(missing.error);
  EXPECT_EQ(missing.error->kind, ErrorKind::missing);
}

ConnectionOptions glove_options(const HidTestbed& tb, const std::string& serial) {
  return tb.options("glove-" + serial,
                    {accept_vid_pid(kDg5Vid, kDg5Pid) & accept_serial(serial), 0});
}

TEST_P(HidTransport, SteadyStreamsFromTwoGlovesStaySeparate) {
  EmulatedHid& a = tb().add(glove("A1", "1-2"));
  EmulatedHid& b = tb().add(glove("B2", "1-3"));
  auto be = std::make_shared<HidBackend>();
  Connection ca(be, glove_options(tb(), "A1"));
  Connection cb(be, glove_options(tb(), "B2"));
  ca.start();
  cb.start();
  // The kernel does not buffer reports for a hidraw node nobody has open:
  // wait for both readers. (Not the device's open count: udevd's rules
  // open new hidraw nodes too.)
  ASSERT_TRUE(eventually([&] { return ca.stats().opens == 1 && cb.stats().opens == 1; }));
  for (std::uint8_t i = 0; i < 50; ++i) {
    ASSERT_TRUE(a.send_input(report(i)));
    ASSERT_TRUE(b.send_input({0x01, static_cast<std::uint8_t>(100 + i), 0, 0, 0, 0, 0, 0, 0}));
  }
  auto pa = drain(ca, 50);
  auto pb = drain(cb, 50);
  ca.stop();
  cb.stop();
  ASSERT_EQ(pa.size(), 50U);
  ASSERT_EQ(pb.size(), 50U);
  for (std::size_t i = 0; i < 50; ++i) {
    EXPECT_EQ(pa[i].device_id, glove_id(tb(), "A1"));
    EXPECT_EQ(pb[i].device_id, glove_id(tb(), "B2"));
    EXPECT_EQ(pa[i].seq, i);
    EXPECT_EQ(pa[i].kind, PacketKind::hid_input);
    ASSERT_EQ(pa[i].bytes.size(), 9U);
    EXPECT_EQ(pa[i].bytes[0], 0x01);  // numbered device: the report id comes first
    EXPECT_EQ(pa[i].bytes[1], i);
    EXPECT_EQ(pb[i].bytes[1], 100 + i);
  }
  EXPECT_EQ(ca.stats().packets, 50U);
  EXPECT_EQ(ca.stats().bytes, 450U);
}

// "short_read=1 oversized=2 packets=2" for failure messages.
std::string error_counts(const Connection& c) {
  const auto st = c.stats();
  std::string t;
  for (std::size_t k = 0; k < kErrorKindCount; ++k) {
    if (st.errors[k] != 0)
      t += std::string(to_string(static_cast<ErrorKind>(k))) + "=" + std::to_string(st.errors[k]) +
           " ";
  }
  return t + "packets=" + std::to_string(st.packets);
}

TEST_P(HidTransport, ShortOversizedAndGarbageReportsAreCountedNotFatal) {
  EmulatedHid& a = tb().add(glove("A1", "1-2"));
  HidOptions ho;
  ho.exact_report_bytes = 9;
  ho.max_report_bytes = 16;
  auto be = std::make_shared<HidBackend>(ho);
  Connection c(be, glove_options(tb(), "A1"));
  c.start();
  ASSERT_TRUE(eventually([&] { return c.stats().opens == 1; }));
  ASSERT_TRUE(a.send_input(report(0)));
  ASSERT_TRUE(a.send_input({0x01, 1, 2}));     // short
  ASSERT_TRUE(a.send_input(Bytes(12, 0x01)));  // longer than the device's report
  ASSERT_TRUE(a.send_input(Bytes(40, 0x01)));  // larger than the buffer
  ASSERT_TRUE(a.send_input(Bytes(40, 0xEE)));  // an id the descriptor lacks
  ASSERT_TRUE(a.send_input(report(1)));
  // hid-core drops the short report ("Event data for report 1 was too
  // short" in dmesg) and the undeclared id before hidraw; the mock hands
  // all four over and the transport rejects each.
  const bool checked = tb().drops_undeclared_reports();
  const std::uint64_t want_short = checked ? 0 : 1;
  const std::uint64_t want_oversized = checked ? 2 : 3;
  auto pk = drain(c, 2);
  ASSERT_TRUE(eventually([&] { return c.stats().errors_total >= want_short + want_oversized; }, 5s))
      << error_counts(c);
  c.stop();
  ASSERT_EQ(pk.size(), 2U);
  EXPECT_EQ(pk[0].bytes[1], 0);
  EXPECT_EQ(pk[1].bytes[1], 1);
  EXPECT_EQ(pk[1].seq, 1U);
  const auto s = c.stats();
  EXPECT_EQ(s.error_count(ErrorKind::short_read), want_short) << error_counts(c);
  EXPECT_EQ(s.error_count(ErrorKind::oversized), want_oversized) << error_counts(c);
  EXPECT_EQ(s.errors_total, want_short + want_oversized) << error_counts(c);
  EXPECT_EQ(s.packets, 2U);
  EXPECT_EQ(s.opens, 1U);
}

TEST_P(HidTransport, RemovalMidStreamThenReaddingReopensWithNothingDuplicated) {
  EmulatedHid& a = tb().add(glove("A1", "1-2"));
  auto be = std::make_shared<HidBackend>();
  EventLog log;
  Connection c(be, glove_options(tb(), "A1"), log.callback());
  c.start();
  ASSERT_TRUE(eventually([&] { return c.stats().opens == 1; }));
  for (std::uint8_t i = 0; i < 20; ++i) ASSERT_TRUE(a.send_input(report(i)));
  auto first = drain(c, 20);
  ASSERT_EQ(first.size(), 20U);
  a.unplug();
  ASSERT_TRUE(eventually([&] { return log.reached(ConnectionState::gone); })) << log.dump();
  a.replug();
  ASSERT_TRUE(eventually([&] { return c.stats().opens == 2; })) << log.dump();
  for (std::uint8_t i = 20; i < 40; ++i) ASSERT_TRUE(a.send_input(report(i)));
  auto second = drain(c, 20);
  c.stop();
  ASSERT_EQ(second.size(), 20U);
  for (std::size_t i = 0; i < 20; ++i) {
    EXPECT_EQ(second[i].seq, 20 + i);
    EXPECT_EQ(second[i].bytes[1], 20 + i);
    EXPECT_EQ(second[i].device_id, first[0].device_id);  // the serial keeps its identity
  }
  EXPECT_TRUE(log.saw_removal()) << log.dump();
  EXPECT_TRUE(log.saw(TransitionCause::reopened)) << log.dump();
}

// The glove unplugged and plugged back 100 times (storm_cycles()): every
// cycle is seen as a removal, reopens under the same stable id, and
// reaches `streaming` with the next report (seq counting on); after the
// storm the process holds as many fds and threads as before it, in the
// same phase.
TEST_P(HidTransport, HotplugStormKeepsTheIdAndLeaksNoFdOrThread) {
  const std::size_t cycles = storm_cycles(tb());  // 100 where a cycle is cheap
  EmulatedHid& a = tb().add(glove("A1", "1-2"));
  auto be = std::make_shared<HidBackend>();
  EventLog log;
  Connection c(be, glove_options(tb(), "A1"), log.callback());
  const auto t0 = std::chrono::steady_clock::now();
  c.start();
  // Cycle n: the (n+1)-th open, then one report through to the queue. The
  // kernel buffers reports only for a hidraw node someone has open.
  std::uint64_t opens_before = 0;  // before this cycle's unplug
  const auto stream_once = [&](std::size_t n) {
    ASSERT_TRUE(eventually([&] { return connected(c) && c.stats().opens > opens_before; }))
        << "cycle " << n << ": not reopened\n"
        << log.dump();
    ASSERT_TRUE(a.send_input(report(static_cast<std::uint8_t>(n))));
    const auto got = drain(c, 1);
    ASSERT_EQ(got.size(), 1U) << "cycle " << n << ": no report\n" << log.dump();
    EXPECT_EQ(got[0].seq, n) << "cycle " << n;
    EXPECT_EQ(got[0].bytes.at(1), static_cast<std::uint8_t>(n)) << "cycle " << n;
    EXPECT_EQ(got[0].device_id, glove_id(tb(), "A1")) << "cycle " << n;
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
    a.unplug();
    ASSERT_TRUE(eventually([&] { return log.losses() > losses_before; }))
        << "cycle " << n << ": the removal was not seen (state " << to_string(c.state()) << ", "
        << c.stats().packets << " packets)\n"
        << log.dump();
    const std::int64_t t1_ns = monotonic_ns();
    a.replug();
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

TEST_P(HidTransport, StalledDeviceIsReportedAndRecovers) {
  EmulatedHid& a = tb().add(glove("A1", "1-2"));
  auto be = std::make_shared<HidBackend>();
  EventLog log;
  auto opts = glove_options(tb(), "A1");
  opts.state.stall_after = tb().short_watchdog();
  Connection c(be, opts, log.callback());
  c.start();
  ASSERT_TRUE(eventually([&] { return c.stats().opens == 1; }));
  ASSERT_TRUE(a.send_input(report(0)));
  ASSERT_EQ(drain(c, 1).size(), 1U);
  ASSERT_TRUE(eventually([&] { return c.state() == ConnectionState::stalled; })) << log.dump();
  ASSERT_TRUE(a.send_input(report(1)));
  ASSERT_EQ(drain(c, 1).size(), 1U);
  ASSERT_TRUE(eventually([&] { return c.state() == ConnectionState::streaming; })) << log.dump();
  c.stop();
  EXPECT_TRUE(log.stalled_then_recovered()) << log.dump();
}

TEST_P(HidTransport, OpeningAMissingNodeIsASpecificError) {
  DeviceInfo d;
  d.path = "/dev/hidraw99";
  d.vendor_id = kDg5Vid;
  d.product_id = kDg5Pid;
  make_device_id(d);
  auto r = HidChannel::open(d, {});
  ASSERT_FALSE(r.channel);
  ASSERT_TRUE(r.error);
  EXPECT_EQ(r.error->kind, ErrorKind::missing);
  EXPECT_NE(r.error->message.find("/dev/hidraw99"), std::string::npos);
}

}  // namespace
}  // namespace demtrack::drivers::test_support
