// Our USB transport (drivers/usb_transport.hpp, libusb) against the guest
// kernel's USB host stack: the cases shared with the umockdev tier
// (tests/drivers/usb_transport_cases.cpp) on a FunctionFS gadget with a
// vendor interface and bulk IN/OUT endpoints on dummy_hcd, standing in for
// an Xsens MTi. Unplug and replug are UDC unbind/rebind; udevd runs in the
// guest, so libusb sees them as hotplug.
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <future>
#include <memory>
#include <thread>

#include "tests/drivers/usb_testbed.hpp"
#include "tests/vm/transport_helpers.hpp"
#include "tests/vm/usb_gadget.hpp"

namespace demtrack::vm {
namespace {

using drivers::test_support::Bytes;
using drivers::test_support::EmulatedUsb;
using drivers::test_support::kMtiPid;
using drivers::test_support::kMtiVid;
using drivers::test_support::make_testbed;
using drivers::test_support::tier_name;
using drivers::test_support::UsbTestbed;
using drivers::test_support::UsbTier;
using drivers::test_support::UsbTransport;

// The gadget and the device side of its FunctionFS function.
class GadgetMti : public EmulatedUsb {
 public:
  explicit GadgetMti(const std::string& serial)
      : gadget_(GadgetSpec{"vmmti", kMtiVid, kMtiPid, 0x0100, "Xsens", "MTi-G-700", serial}) {
    EXPECT_EQ(gadget_.error(), "");
    EXPECT_EQ(gadget_.add_ffs("mti"), "");
    ffs_ = std::make_unique<FunctionFs>("mti");
    EXPECT_EQ(ffs_->error(), "");
    ffs_->answer_control_in(0x01, Bytes(serial.begin(), serial.end()));
    EXPECT_EQ(gadget_.bind(), "");
    EXPECT_TRUE(eventually([&] { return ffs_->enabled(); }))
        << "the host never configured the function";
  }
  ~GadgetMti() override {
    stop_sending();
    (void)gadget_.unbind();
    ffs_.reset();
  }

  // dummy_hcd's root hub is bus 1; the gadget sits on its port 1.
  std::string bus_path() const override { return "1-1"; }
  std::string path() const override {
    const std::string dev = "/sys/bus/usb/devices/" + bus_path();
    char p[16];
    const auto number = [](const std::string& text) {
      return static_cast<int>(std::strtol(text.c_str(), nullptr, 10));
    };
    std::snprintf(p, sizeof p, "%03d:%03d", number(read_file(dev + "/busnum")),
                  number(read_file(dev + "/devnum")));
    return p;
  }
  // A write on the IN endpoint blocks until the host reads: a thread
  // sends, as fast as the host takes the transfers.
  void send_bulk_in(std::vector<Bytes> transfers) override {
    stop_sending();
    stop_ = false;
    sender_ = std::thread([this, transfers = std::move(transfers)] {
      for (const auto& t : transfers) {
        while (!stop_ && ffs_->write_in(t, 200) != static_cast<long>(t.size())) {
        }
      }
    });
  }
  std::future<Bytes> next_bulk_out() override {
    return std::async(std::launch::async, [this] { return ffs_->read_out(512, 5000); });
  }
  std::vector<Bytes> control_out() const override { return ffs_->control_out(); }
  void unplug() override {
    stop_sending();
    EXPECT_EQ(gadget_.unbind(), "");
  }
  // The kernel fails I/O on endpoint files opened before a disconnect.
  void replug() override {
    EXPECT_EQ(gadget_.bind(), "");
    EXPECT_TRUE(eventually([&] { return ffs_->enabled(); }));
    EXPECT_EQ(ffs_->reopen_endpoints(), "");
  }

 private:
  void stop_sending() {
    stop_ = true;
    if (sender_.joinable()) sender_.join();
  }
  Gadget gadget_;
  std::unique_ptr<FunctionFs> ffs_;
  std::thread sender_;
  std::atomic<bool> stop_{false};
};

class GadgetTestbed : public UsbTestbed {
 public:
  void require() override {
    DEMTRACK_VM_REQUIRE(usb_gadget_available(),
                        "configfs USB gadgets on a UDC (libcomposite, dummy_hcd)");
  }
  // One UDC (dummy_hcd), so one device.
  EmulatedUsb& add(const std::string& serial) override {
    EXPECT_EQ(dev_, nullptr) << "the guest has one UDC: one gadget at a time";
    dev_ = std::make_unique<GadgetMti>(serial);
    return *dev_;
  }
  std::uint16_t bulk_max_packet() const override { return 512; }  // high speed
  drivers::ConnectionOptions options(std::string name,
                                     drivers::DeviceMatcher matcher) const override {
    return guest_options(std::move(name), std::move(matcher));
  }
  std::chrono::milliseconds short_watchdog() const override { return 300ms; }
  // Every replug is a full enumeration by the guest's hub driver (the
  // port's 100 ms debounce, dummy_hcd's 50 ms reset, the configuration,
  // udevd's event for libusb's hotplug) on an emulated CPU: about 0.5–0.7 s
  // a cycle (the whole binary measured 56 s with 100 cycles, within the
  // tier's 120 s per binary). DEMTRACK_STORM_CYCLES overrides.
  std::size_t storm_cycles() const override { return 100; }
  void settle() override { settle_udev(); }

 private:
  std::unique_ptr<GadgetMti> dev_;
};

INSTANTIATE_TEST_SUITE_P(Kernel, UsbTransport,
                         ::testing::Values(UsbTier{"gadget",
                                                   make_testbed<UsbTestbed, GadgetTestbed>}),
                         tier_name<UsbTier>);

}  // namespace
}  // namespace demtrack::vm
