// Our HID transport (drivers/hid_transport.hpp, hidapi on hidraw) against
// the guest kernel: the cases shared with the umockdev tier
// (tests/drivers/hid_transport_cases.cpp) on uhid devices, so a difference
// between mock and kernel fails here; then what only the kernel has: a
// 1 kHz stream into hidraw's buffer, and the same transport through a real
// USB stack (an f_hid gadget on dummy_hcd) with UDC unbind/rebind as
// unplug/replug.
#include <fcntl.h>
#include <poll.h>
#include <time.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <map>
#include <memory>
#include <thread>

#include "drivers/acceptor.hpp"
#include "drivers/connection.hpp"
#include "drivers/hid_transport.hpp"
#include "tests/drivers/hid_testbed.hpp"
#include "tests/vm/transport_helpers.hpp"
#include "tests/vm/uhid_device.hpp"
#include "tests/vm/usb_gadget.hpp"

namespace demtrack::vm {
namespace {

using drivers::accept_serial;
using drivers::accept_vid_pid;
using drivers::ConnectionState;
using drivers::HidBackend;
using drivers::HidChannel;
using drivers::HidOptions;
using drivers::TransitionCause;
using drivers::test_support::Bytes;
using drivers::test_support::dg5_report_descriptor;
using drivers::test_support::EmulatedHid;
using drivers::test_support::HidDeviceSpec;
using drivers::test_support::HidTestbed;
using drivers::test_support::HidTier;
using drivers::test_support::HidTransport;
using drivers::test_support::kDg5Pid;
using drivers::test_support::kDg5Product;
using drivers::test_support::kDg5Vid;
using drivers::test_support::make_testbed;
using drivers::test_support::tier_name;

// uhid devices: the kernel creates a real hid device, hid-generic binds
// it and hidraw serves it, with no USB below.
class UhidGlove : public EmulatedHid {
 public:
  explicit UhidGlove(const HidDeviceSpec& spec) : dev_(uhid_spec(spec)) {
    EXPECT_EQ(dev_.error(), "");
    for (const auto& [id, bytes] : spec.features) dev_.set_feature(id, bytes);
    EXPECT_TRUE(eventually([&] { return !dev_.hidraw_node().empty(); }, 5s))
        << "no hidraw node for " << spec.serial;
  }
  std::string node() const override { return dev_.hidraw_node(); }
  bool send_input(const Bytes& report) override { return dev_.send_input(report); }
  std::vector<Bytes> outputs() const override { return dev_.outputs(); }
  std::vector<Bytes> feature_sets() const override { return dev_.feature_sets(); }
  void unplug() override { dev_.destroy(); }
  void replug() override { EXPECT_EQ(dev_.create(), ""); }

 private:
  static UhidSpec uhid_spec(const HidDeviceSpec& spec) {
    UhidSpec s;
    s.name = kDg5Product;
    s.phys = "usb-vm-" + spec.port + "/input0";
    s.uniq = spec.serial;
    s.vendor = kDg5Vid;
    s.product = kDg5Pid;
    s.report_descriptor = spec.report_descriptor;
    return s;
  }
  UhidDevice dev_;
};

class UhidTestbed : public HidTestbed {
 public:
  void require() override { DEMTRACK_VM_REQUIRE(uhid_available(), "/dev/uhid (uhid module)"); }
  EmulatedHid& add(const HidDeviceSpec& spec) override {
    devs_.push_back(std::make_unique<UhidGlove>(spec));
    return *devs_.back();
  }
  bool behind_usb_interface() const override { return false; }
  bool drops_undeclared_reports() const override { return true; }
  drivers::ConnectionOptions options(std::string name,
                                     drivers::DeviceMatcher matcher) const override {
    return guest_options(std::move(name), std::move(matcher));
  }
  std::chrono::milliseconds short_watchdog() const override { return 300ms; }
  // A uhid cycle itself is quick (100 cycles measured 14 s), but each one
  // gives udevd a handful of events whose rules run programs on the
  // emulated CPU; settle() waits for them before the next case (the whole
  // binary measured 12.4 s with the 100 cycles). DEMTRACK_STORM_CYCLES
  // overrides.
  std::size_t storm_cycles() const override { return 100; }
  void settle() override { settle_udev(); }

 private:
  std::vector<std::unique_ptr<UhidGlove>> devs_;
};

INSTANTIATE_TEST_SUITE_P(Kernel, HidTransport,
                         ::testing::Values(HidTier{"uhid", make_testbed<HidTestbed, UhidTestbed>}),
                         tier_name<HidTier>);

std::vector<std::uint8_t> report(std::uint8_t n) { return {0x01, n, 2, 3, 4, 5, 6, 7, 8}; }

drivers::ConnectionOptions glove_options(const std::string& serial) {
  return guest_options("glove-" + serial,
                       {accept_vid_pid(kDg5Vid, kDg5Pid) & accept_serial(serial), 0});
}

// Kernel only: the mock has no hidraw buffer to overflow.
TEST(HidTransportKernel, ReadsA1kHzStreamInOrder) {
  DEMTRACK_VM_REQUIRE(uhid_available(), "/dev/uhid (uhid module)");
  UhidTestbed tb;
  HidDeviceSpec spec;
  spec.serial = "A1";
  spec.port = "1-2";
  EmulatedHid& a = tb.add(spec);
  const PinnedToOneCpu pin;  // emitter, reader (and uhid's thread) share one vCPU
  auto be = std::make_shared<HidBackend>();
  drivers::Connection c(be, glove_options("A1"));
  c.start();
  ASSERT_TRUE(eventually([&] { return c.stats().opens == 1; }));
  constexpr std::uint32_t kReports = 1000;
  std::uint64_t late = 0;  // deadlines the emitter missed (re-anchored)
  std::thread emitter([&] {
    Pacer pacer(1000000);  // 1 kHz
    for (std::uint32_t i = 0; i < kReports; ++i) {
      std::vector<std::uint8_t> r = report(0);
      r[1] = static_cast<std::uint8_t>(i);
      r[2] = static_cast<std::uint8_t>(i >> 8);
      if (!a.send_input(r)) return;
      pacer.wait();
    }
    late = pacer.late();
  });
  std::vector<Packet> got = drain(c, kReports, 10s);
  emitter.join();
  // Whatever the kernel's hidraw buffer dropped (a stalled emulated CPU)
  // never arrives: collect until quiet.
  for (auto more = drain(c, kReports, 500ms); !more.empty(); more = drain(c, kReports, 500ms)) {
    got.insert(got.end(), more.begin(), more.end());
  }
  c.stop();
  ASSERT_FALSE(got.empty());
  std::vector<std::uint32_t> numbers;
  for (std::size_t i = 0; i < got.size(); ++i) {
    ASSERT_EQ(got[i].bytes.size(), 9U);
    numbers.push_back(got[i].bytes[1] | (static_cast<std::uint32_t>(got[i].bytes[2]) << 8));
    EXPECT_EQ(got[i].seq, i) << "Connection sequence numbers must have no gap";
    if (i > 0) {
      ASSERT_GT(numbers[i], numbers[i - 1]) << "reordered or duplicated at " << i;
      EXPECT_GE(got[i].t_ns, got[i - 1].t_ns);
    }
  }
  EXPECT_EQ(numbers.front(), 0U);
  const std::size_t lost = kReports - got.size();
  RecordProperty("reports_lost", static_cast<int>(lost));
  const double span_ms = static_cast<double>(got.back().t_ns - got.front().t_ns) / 1e6;
  std::printf(
      "1 kHz through HidBackend+Connection: %zu of %u received over %.1f ms (%llu late "
      "deadlines)\n",
      got.size(), kReports, span_ms, static_cast<unsigned long long>(late));
  EXPECT_LE(lost, kReports / 100)
      << "hidraw dropped reports: the reader fell behind a 1 kHz stream";
}

// --- the same transport through a real USB stack -----------------------

class HidTransportUsbGadget : public ::testing::Test {
 protected:
  void SetUp() override {
    DEMTRACK_VM_REQUIRE(usb_gadget_available(),
                        "configfs USB gadgets on a UDC (libcomposite, dummy_hcd)");
    gadget_ = std::make_unique<Gadget>(
        GadgetSpec{"vmhidt", kDg5Vid, kDg5Pid, 0x0123, "5DT", "Data Glove 5 Ultra", "A1"});
    ASSERT_EQ(gadget_->error(), "");
    ASSERT_EQ(gadget_->add_hid("usb0", dg5_report_descriptor(), 9), "");
    ASSERT_EQ(gadget_->bind(), "");
    ASSERT_TRUE(eventually([&] {
      return !HidBackend(HidOptions{}, kDg5Vid, kDg5Pid).enumerate().empty();
    })) << "usbhid gave no hidraw node for the gadget";
    hidg_ = ::open(gadget_->hidg_node("usb0").c_str(), O_RDWR | O_CLOEXEC);
    ASSERT_GE(hidg_, 0);
  }
  // usbcore removes the hidraw node asynchronously after the unbind: wait,
  // so the next case does not enumerate a glove that is going away.
  void TearDown() override {
    if (hidg_ >= 0) ::close(hidg_);
    gadget_.reset();
    EXPECT_TRUE(eventually([] {
      return HidBackend(HidOptions{}, kDg5Vid, kDg5Pid).enumerate().empty();
    })) << "the gadget's hidraw node outlived the gadget";
  }
  bool send(const std::vector<std::uint8_t>& r) {
    pollfd p{hidg_, POLLOUT, 0};
    if (poll(&p, 1, 3000) != 1) return false;
    return ::write(hidg_, r.data(), r.size()) == static_cast<ssize_t>(r.size());
  }
  std::unique_ptr<Gadget> gadget_;
  int hidg_ = -1;
};

TEST_F(HidTransportUsbGadget, EnumeratesLikeTheMockWithInterfaceAndStrings) {
  HidBackend be(HidOptions{}, kDg5Vid, kDg5Pid);
  auto devs = be.enumerate();
  ASSERT_EQ(devs.size(), 1U);
  const auto& a = devs[0];
  // Through usbcore the id matches the umockdev tier's exactly.
  EXPECT_EQ(a.id, "hid:5d70:0011:sn=A1:if0");
  EXPECT_EQ(a.interface_number, 0);
  EXPECT_EQ(a.manufacturer, "5DT");
  EXPECT_EQ(a.product, "Data Glove 5 Ultra");
  EXPECT_EQ(a.usage_page, 0xFF00);
  EXPECT_EQ(a.usage, 0x0001);
  auto opened = be.open(a);
  ASSERT_TRUE(opened.channel) << opened.error->message;
  auto desc = static_cast<HidChannel*>(opened.channel.get())->report_descriptor();
  ASSERT_FALSE(desc.error) << desc.error->message;
  EXPECT_EQ(desc.bytes, dg5_report_descriptor());
}

TEST_F(HidTransportUsbGadget, StreamsAndReconnectsAcrossUdcUnbindRebind) {
  auto be = std::make_shared<HidBackend>(HidOptions{}, kDg5Vid, kDg5Pid);
  EventLog log;
  drivers::Connection c(be, glove_options("A1"), log.callback());
  c.start();
  ASSERT_TRUE(eventually([&] { return c.stats().opens == 1; })) << log.dump();
  std::thread device([&] {
    for (std::uint8_t i = 0; i < 20; ++i) (void)send(report(i));
  });
  auto first = drain(c, 20);
  device.join();
  ASSERT_EQ(first.size(), 20U);
  for (std::size_t i = 0; i < 20; ++i) EXPECT_EQ(first[i].bytes[1], i);
  EXPECT_EQ(first[0].device_id, "hid:5d70:0011:sn=A1:if0");

  ASSERT_EQ(gadget_->unbind(), "");
  ASSERT_TRUE(eventually([&] { return log.reached(ConnectionState::gone); })) << log.dump();
  // An unplug, like the umockdev tier's removal: the cause must say so.
  EXPECT_TRUE(log.any([](const auto& e) {
    return e.to == ConnectionState::gone && e.cause == TransitionCause::removed;
  })) << log.dump();
  ASSERT_EQ(gadget_->bind(), "");
  ASSERT_TRUE(eventually([&] { return c.stats().opens == 2; })) << log.dump();
  std::thread device2([&] {
    for (std::uint8_t i = 20; i < 40; ++i) (void)send(report(i));
  });
  auto second = drain(c, 20);
  device2.join();
  c.stop();
  ASSERT_EQ(second.size(), 20U);
  for (std::size_t i = 0; i < 20; ++i) {
    EXPECT_EQ(second[i].seq, 20 + i);
    EXPECT_EQ(second[i].bytes[1], 20 + i);
    EXPECT_EQ(second[i].device_id, first[0].device_id);
  }
  EXPECT_TRUE(log.saw(TransitionCause::reopened)) << log.dump();
}

}  // namespace
}  // namespace demtrack::vm
