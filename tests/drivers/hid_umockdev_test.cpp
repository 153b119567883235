// Tier 1 for the HID transport: hidapi (hidraw backend) against umockdev
// testbeds that emulate gloves with report descriptors, input reports,
// output and feature reports, removal and re-adding. The behaviour tests
// are shared with the virtual-kernel tier (hid_transport_cases.cpp); this
// file holds the testbed and what only the mock can check.
#include <linux/hidraw.h>
#include <linux/ioctl.h>
#include <umockdev.h>

#include <gtest/gtest.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <deque>
#include <map>
#include <mutex>
#include <thread>

#include "drivers/connection.hpp"
#include "drivers/hid_transport.hpp"
#include "tests/drivers/connection_test_support.hpp"
#include "tests/drivers/hid_testbed.hpp"
#include "tests/drivers/umockdev_env.hpp"

namespace demtrack::drivers {
namespace {

using namespace std::chrono_literals;

using test_support::Bytes;
using test_support::HidDeviceSpec;

class UmockdevHidTestbed;

// One emulated hidraw device: what the ioctl/read/write handlers serve and
// capture. Handlers run on umockdev's worker thread, hence the mutex.
class MockHid : public test_support::EmulatedHid {
 public:
  MockHid(UmockdevHidTestbed& tb, HidDeviceSpec s, std::string node)
      : tb_(tb), spec(std::move(s)), node_name(std::move(node)) {}

  std::string node() const override { return "/dev/" + node_name; }
  bool send_input(const Bytes& r) override {
    std::lock_guard lock(m);
    inputs.push_back(r);
    return true;
  }
  std::vector<Bytes> outputs() const override {
    std::lock_guard lock(m);
    return written;
  }
  std::vector<Bytes> feature_sets() const override {
    std::lock_guard lock(m);
    return set_features;
  }
  void unplug() override;
  void replug() override;

  UmockdevHidTestbed& tb_;
  HidDeviceSpec spec;
  std::string node_name;  // "hidraw0"
  std::string home_port;  // where it was first plugged
  mutable std::mutex m;
  std::deque<Bytes> inputs;
  std::vector<Bytes> written;
  std::vector<Bytes> set_features;
  bool unplugged = false;  // reads fail with EIO, as hidraw does after disconnect
  UMockdevIoctlBase* handler = nullptr;
};

gboolean on_ioctl(UMockdevIoctlBase*, UMockdevIoctlClient* client, gpointer user) {
  auto* dev = static_cast<MockHid*>(user);
  const gulong req = umockdev_ioctl_client_get_request(client);
  UMockdevIoctlData* arg = umockdev_ioctl_client_get_arg(client);
  GError* err = nullptr;
  if (req == HIDIOCGRDESCSIZE) {
    UMockdevIoctlData* d = umockdev_ioctl_data_resolve(arg, 0, sizeof(int), &err);
    if (!d) return FALSE;
    const int size = static_cast<int>(dev->spec.report_descriptor.size());
    umockdev_ioctl_data_update(d, 0, reinterpret_cast<guint8*>(const_cast<int*>(&size)),
                               sizeof size);
    umockdev_ioctl_client_complete(client, 0, 0);
    return TRUE;
  }
  if (req == HIDIOCGRDESC) {
    UMockdevIoctlData* d =
        umockdev_ioctl_data_resolve(arg, 0, sizeof(hidraw_report_descriptor), &err);
    if (!d) return FALSE;
    hidraw_report_descriptor rd{};
    std::memcpy(&rd, d->data, sizeof rd);
    const Bytes& desc = dev->spec.report_descriptor;
    rd.size = static_cast<std::uint32_t>(desc.size());
    std::memcpy(rd.value, desc.data(), desc.size());
    umockdev_ioctl_data_update(d, 0, reinterpret_cast<guint8*>(&rd), sizeof rd);
    umockdev_ioctl_client_complete(client, 0, 0);
    return TRUE;
  }
  if (req == HIDIOCGRAWINFO) {
    UMockdevIoctlData* d = umockdev_ioctl_data_resolve(arg, 0, sizeof(hidraw_devinfo), &err);
    if (!d) return FALSE;
    hidraw_devinfo info{};
    info.bustype = 3;  // BUS_USB
    info.vendor = test_support::kDg5Vid;
    info.product = test_support::kDg5Pid;
    umockdev_ioctl_data_update(d, 0, reinterpret_cast<guint8*>(&info), sizeof info);
    umockdev_ioctl_client_complete(client, 0, 0);
    return TRUE;
  }
  if (_IOC_TYPE(req) == 'H' && (_IOC_NR(req) == 0x07 || _IOC_NR(req) == 0x06)) {
    const std::size_t len = _IOC_SIZE(req);
    UMockdevIoctlData* d = umockdev_ioctl_data_resolve(arg, 0, len, &err);
    if (!d) return FALSE;
    std::lock_guard lock(dev->m);
    if (_IOC_NR(req) == 0x06) {  // HIDIOCSFEATURE
      dev->set_features.emplace_back(d->data, d->data + len);
      umockdev_ioctl_client_complete(client, static_cast<glong>(len), 0);
      return TRUE;
    }
    // HIDIOCGFEATURE: byte 0 names the report.
    const auto f = len == 0 ? dev->spec.features.end() : dev->spec.features.find(d->data[0]);
    if (f == dev->spec.features.end()) {
      umockdev_ioctl_client_complete(client, -1, EINVAL);
      return TRUE;
    }
    const std::size_t n = std::min(len, f->second.size());
    umockdev_ioctl_data_update(d, 0, const_cast<guint8*>(f->second.data()), static_cast<gint>(n));
    umockdev_ioctl_client_complete(client, static_cast<glong>(n), 0);
    return TRUE;
  }
  umockdev_ioctl_client_complete(client, -1, ENOTTY);
  return TRUE;
}

gboolean on_read(UMockdevIoctlBase*, UMockdevIoctlClient* client, gpointer user) {
  auto* dev = static_cast<MockHid*>(user);
  UMockdevIoctlData* arg = umockdev_ioctl_client_get_arg(client);
  std::lock_guard lock(dev->m);
  if (dev->unplugged) {
    umockdev_ioctl_client_complete(client, -1, EIO);
    return TRUE;
  }
  if (dev->inputs.empty()) {
    umockdev_ioctl_client_complete(client, -1, EAGAIN);
    return TRUE;
  }
  auto report = std::move(dev->inputs.front());
  dev->inputs.pop_front();
  const std::size_t n =
      std::min<std::size_t>(report.size(), static_cast<std::size_t>(arg->data_len));
  umockdev_ioctl_data_update(arg, 0, report.data(), static_cast<gint>(n));
  umockdev_ioctl_client_complete(client, static_cast<glong>(n), 0);
  return TRUE;
}

gboolean on_write(UMockdevIoctlBase*, UMockdevIoctlClient* client, gpointer user) {
  auto* dev = static_cast<MockHid*>(user);
  UMockdevIoctlData* arg = umockdev_ioctl_client_get_arg(client);
  std::lock_guard lock(dev->m);
  dev->written.emplace_back(arg->data, arg->data + arg->data_len);
  umockdev_ioctl_client_complete(client, arg->data_len, 0);
  return TRUE;
}

class UmockdevHidTestbed : public test_support::HidTestbed {
 public:
  UmockdevHidTestbed() : tb_(umockdev_testbed_new()) {}
  ~UmockdevHidTestbed() override {
    for (auto& d : devs_) {
      if (d->handler) g_object_unref(d->handler);
    }
    g_object_unref(tb_);
  }

  // Nodes are numbered in order of adding: hidraw0, hidraw1, ...
  MockHid& add(const HidDeviceSpec& spec) override {
    devs_.push_back(
        std::make_unique<MockHid>(*this, spec, "hidraw" + std::to_string(devs_.size())));
    plug(*devs_.back());
    return *devs_.back();
  }
  bool behind_usb_interface() const override { return true; }
  bool drops_undeclared_reports() const override { return false; }
  ConnectionOptions options(std::string name, DeviceMatcher matcher) const override {
    return test_support::quick_options(std::move(name), std::move(matcher), 80ms);
  }
  std::chrono::milliseconds short_watchdog() const override { return 80ms; }
  std::size_t harness_fds() const override { return test::umockdev_ioctl_connection_fds(); }

  // (Re-)adds the sysfs chain and node; the ioctl handler must be attached
  // before the node exists.
  void plug(MockHid& dev) {
    if (!dev.handler) {
      dev.handler = umockdev_ioctl_base_new();
      g_signal_connect(dev.handler, "handle-ioctl", G_CALLBACK(on_ioctl), &dev);
      g_signal_connect(dev.handler, "handle-read", G_CALLBACK(on_read), &dev);
      g_signal_connect(dev.handler, "handle-write", G_CALLBACK(on_write), &dev);
    }
    {
      std::lock_guard lock(dev.m);
      dev.unplugged = false;
    }
    GError* err = nullptr;
    const std::string devnode = dev.node();
    ASSERT_TRUE(umockdev_testbed_attach_ioctl(tb_, devnode.c_str(), dev.handler, &err))
        << (err ? err->message : "");
    const std::string& node = dev.node_name;
    const std::string& port = dev.spec.port;
    const std::string minor = node.substr(6);
    const std::string usb = "/devices/pci0000:00/0000:00:14.0/usb1/" + port;
    const std::string intf = usb + "/" + port + ":1.0";
    const std::string hid = intf + "/0003:5D70:0011.000" + minor;
    const std::string desc =
        "P: " + hid + "/hidraw/" + node + "\n" + "N: " + node + "=00\n" + "E: DEVNAME=/dev/" +
        node + "\nE: SUBSYSTEM=hidraw\nA: dev=241:" + minor + "\nL: device=../..\n\n" +
        "P: " + hid + "\nE: SUBSYSTEM=hid\nE: DRIVER=hid-generic\n" +
        "E: HID_ID=0003:00005D70:00000011\nE: HID_NAME=5DT " + test_support::kDg5Product +
        "\nE: HID_PHYS=usb-0000:00:14.0-" + port + "/input0\nE: HID_UNIQ=" + dev.spec.serial +
        "\nH: report_descriptor=" + test::umockdev_hex(dev.spec.report_descriptor) + "\n\n" +
        "P: " + intf +
        "\nE: SUBSYSTEM=usb\nE: DEVTYPE=usb_interface\nA: bInterfaceNumber=00\n"
        "A: bInterfaceClass=03\n\n" +
        "P: " + usb +
        "\nE: SUBSYSTEM=usb\nE: DEVTYPE=usb_device\nA: idVendor=5d70\nA: idProduct=0011\n"
        "A: manufacturer=5DT\nA: product=" +
        test_support::kDg5Product + "\nA: serial=" + dev.spec.serial +
        "\nA: bcdDevice=0100\nA: busnum=1\nA: devnum=" + minor + "2\n";
    ASSERT_TRUE(umockdev_testbed_add_from_string(tb_, desc.c_str(), &err))
        << (err ? err->message : "");
    // Leaf first, so every class link goes with its device.
    paths_[&dev] = {"/sys" + hid + "/hidraw/" + node, "/sys" + hid, "/sys" + intf, "/sys" + usb};
  }

  // Removes the device the way a replug does: reads fail, the node and the
  // sysfs entries go away.
  void unplug(MockHid& dev) {
    {
      std::lock_guard lock(dev.m);
      dev.unplugged = true;
    }
    for (const auto& p : paths_[&dev]) umockdev_testbed_remove_device(tb_, p.c_str());

    GError* err = nullptr;
    umockdev_testbed_detach_ioctl(tb_, dev.node().c_str(), &err);
    if (err) g_error_free(err);
  }

 private:
  UMockdevTestbed* tb_;
  std::vector<std::unique_ptr<MockHid>> devs_;
  std::map<MockHid*, std::vector<std::string>> paths_;
};

void MockHid::unplug() { tb_.unplug(*this); }

// Back on another port (below a hub, then back where it was, and so on):
// only the serial names the glove.
void MockHid::replug() {
  if (home_port.empty()) home_port = spec.port;
  spec.port = spec.port == home_port ? home_port + ".1" : home_port;
  tb_.plug(*this);
}

using test_support::HidTier;
using test_support::HidTransport;

INSTANTIATE_TEST_SUITE_P(
    Umockdev, HidTransport,
    ::testing::Values(HidTier{
        "hidraw", test_support::make_testbed<test_support::HidTestbed, UmockdevHidTestbed>}),
    test_support::tier_name<HidTier>);

TEST(HidUmockdev, RunsUnderThePreload) { EXPECT_TRUE(test::umockdev_preloaded()); }

}  // namespace
}  // namespace demtrack::drivers
