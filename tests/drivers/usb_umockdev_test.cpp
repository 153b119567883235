// Tier 1 for the USB transport: libusb against a umockdev testbed that
// emulates a vendor-class device (bulk IN 0x81, bulk OUT 0x02, interrupt IN
// 0x83) by answering the usbfs ioctls: claim, URB submit/reap/discard,
// control transfers, clear-halt; plus removal and re-adding. The behaviour
// tests are shared with the virtual-kernel tier (usb_transport_cases.cpp);
// this file holds the testbed and what only the mock can do (two identical
// devices, an interrupt endpoint, babble and stalls on demand).
#include <linux/ioctl.h>
#include <linux/usbdevice_fs.h>
#include <umockdev.h>

#include <gtest/gtest.h>

#include <atomic>
#include <cerrno>
#include <cstddef>
#include <cstdio>
#include <cstring>
#include <deque>
#include <future>
#include <map>
#include <mutex>
#include <thread>

#include "drivers/connection.hpp"
#include "drivers/usb_transport.hpp"
#include "tests/drivers/connection_test_support.hpp"
#include "tests/drivers/umockdev_env.hpp"
#include "tests/drivers/usb_testbed.hpp"

namespace demtrack::drivers {
namespace {

using namespace std::chrono_literals;

const std::vector<std::uint8_t> kDescriptors = {
    // device: USB 2.0, vendor class, ep0 64, VID 0x2639 PID 0x0017, 3 strings, 1 config
    0x12, 0x01, 0x00, 0x02, 0x00, 0x00, 0x00, 0x40, 0x39, 0x26, 0x17, 0x00, 0x00, 0x01, 0x01, 0x02,
    0x03, 0x01,
    // configuration 1, 1 interface, total 39 bytes
    0x09, 0x02, 0x27, 0x00, 0x01, 0x01, 0x00, 0x80, 0x32,
    // interface 0, 3 endpoints, vendor class
    0x09, 0x04, 0x00, 0x00, 0x03, 0xFF, 0x00, 0x00, 0x00,
    // bulk IN 0x81 (64), bulk OUT 0x02 (64), interrupt IN 0x83 (8, 1 ms)
    0x07, 0x05, 0x81, 0x02, 0x40, 0x00, 0x00, 0x07, 0x05, 0x02, 0x02, 0x40, 0x00, 0x00, 0x07, 0x05,
    0x83, 0x03, 0x08, 0x00, 0x01};

struct Urb {
  UMockdevIoctlData* urb = nullptr;     // the client's struct usbdevfs_urb
  UMockdevIoctlData* buffer = nullptr;  // its data buffer
  std::uint8_t endpoint = 0;
  std::uint8_t type = 0;
  int length = 0;
};

usbdevfs_urb* urb_of(UMockdevIoctlData* d) { return reinterpret_cast<usbdevfs_urb*>(d->data); }

using test_support::Bytes;

class UmockdevUsbTestbed;

// The emulated device. Handlers run on umockdev's worker thread.
struct MockUsb : test_support::EmulatedUsb {
  MockUsb(UmockdevUsbTestbed& testbed, std::string n, std::string sn, int dn)
      : tb(testbed), name(std::move(n)), serial(std::move(sn)), devnum(dn) {}

  std::string bus_path() const override { return name; }
  std::string path() const override {
    char p[8];
    std::snprintf(p, sizeof p, "001:%03d", devnum);
    return p;
  }
  void send_bulk_in(std::vector<Bytes> transfers) override {
    for (auto& t : transfers) push(0x81, std::move(t));
  }
  // OUT transfers are captured as they are submitted; the future waits for
  // the one after those captured so far.
  std::future<Bytes> next_bulk_out() override {
    std::size_t seen = 0;
    {
      std::lock_guard lock(m);
      seen = bulk_out.size();
    }
    return std::async(std::launch::async, [this, seen] {
      const bool came = test_support::eventually(
          [&] {
            std::lock_guard lock(m);
            return bulk_out.size() > seen;
          },
          5s);
      std::lock_guard lock(m);
      return came ? bulk_out[seen] : Bytes{};
    });
  }
  std::vector<Bytes> control_out() const override {
    std::lock_guard lock(m);
    return control_outs;
  }
  void unplug() override;
  void replug() override;

  UmockdevUsbTestbed& tb;
  std::string name;  // "1-2"
  std::string serial;
  int devnum = 2;
  mutable std::mutex m;
  std::map<std::uint8_t, std::deque<std::vector<std::uint8_t>>> in_data;  // per IN endpoint
  std::deque<Urb> pending;                                                // waiting IN URBs
  std::deque<std::pair<Urb, int>> ready;                                  // reapable (status)
  std::vector<std::vector<std::uint8_t>> bulk_out;
  std::vector<std::vector<std::uint8_t>> control_outs;
  std::map<std::uint8_t, int> stall_next;  // endpoint → stall the next N URBs
  int claims = 0;
  int disconnect_claims = 0;
  int clear_halts = 0;
  bool unplugged = false;
  UMockdevIoctlBase* handler = nullptr;

  void push(std::uint8_t ep, std::vector<std::uint8_t> d) {
    std::lock_guard lock(m);
    in_data[ep].push_back(std::move(d));
    match_locked();
  }
  // Completes pending IN URBs for which data is queued.
  void match_locked() {
    for (auto it = pending.begin(); it != pending.end();) {
      auto& q = in_data[it->endpoint];
      if (stall_next[it->endpoint] > 0) {
        --stall_next[it->endpoint];
        set_result(*it, {}, -EPIPE);
        it = pending.erase(it);
        continue;
      }
      if (q.empty()) {
        ++it;
        continue;
      }
      auto d = std::move(q.front());
      q.pop_front();
      if (static_cast<int>(d.size()) > it->length) {
        // More than the URB holds: the kernel reports babble (-EOVERFLOW).
        d.resize(static_cast<std::size_t>(it->length));
        set_result(*it, d, -EOVERFLOW);
      } else {
        set_result(*it, d, 0);
      }
      it = pending.erase(it);
    }
  }
  void set_result(Urb u, const std::vector<std::uint8_t>& d, int status, int offset = 0) {
    if (!d.empty() && u.buffer)
      umockdev_ioctl_data_update(u.buffer, static_cast<gsize>(offset),
                                 const_cast<guint8*>(d.data()), static_cast<gint>(d.size()));
    urb_of(u.urb)->actual_length = static_cast<int>(d.size());
    ready.emplace_back(u, status);
  }
};

gboolean on_ioctl(UMockdevIoctlBase*, UMockdevIoctlClient* client, gpointer user) {
  auto* dev = static_cast<MockUsb*>(user);
  const gulong req = umockdev_ioctl_client_get_request(client);
  UMockdevIoctlData* arg = umockdev_ioctl_client_get_arg(client);
  GError* err = nullptr;
  std::lock_guard lock(dev->m);
  // After a disconnect usbfs still lets the client reap the URBs it killed
  // (status -ESHUTDOWN); everything else fails with ENODEV.
  const bool reap = req == USBDEVFS_REAPURB || req == USBDEVFS_REAPURBNDELAY;
  if (dev->unplugged && !(reap && !dev->ready.empty())) {
    umockdev_ioctl_client_complete(client, -1, ENODEV);
    return TRUE;
  }
  switch (req) {
    case USBDEVFS_GET_CAPABILITIES: {
      UMockdevIoctlData* d = umockdev_ioctl_data_resolve(arg, 0, sizeof(std::uint32_t), &err);
      std::uint32_t caps = USBDEVFS_CAP_ZERO_PACKET | USBDEVFS_CAP_BULK_CONTINUATION;
      if (d) umockdev_ioctl_data_update(d, 0, reinterpret_cast<guint8*>(&caps), sizeof caps);
      umockdev_ioctl_client_complete(client, 0, 0);
      return TRUE;
    }
    case USBDEVFS_GETDRIVER:
      umockdev_ioctl_client_complete(client, -1, ENODATA);  // no kernel driver bound
      return TRUE;
    case USBDEVFS_DISCONNECT_CLAIM:
      // libusb's auto-detach path: "detach any kernel driver, then claim".
      ++dev->disconnect_claims;
      [[fallthrough]];
    case USBDEVFS_CLAIMINTERFACE:
      ++dev->claims;
      umockdev_ioctl_client_complete(client, 0, 0);
      return TRUE;
    case USBDEVFS_CLEAR_HALT:
      ++dev->clear_halts;
      umockdev_ioctl_client_complete(client, 0, 0);
      return TRUE;
    case USBDEVFS_RELEASEINTERFACE:
    case USBDEVFS_SETINTERFACE:
    case USBDEVFS_RESET:
    case USBDEVFS_IOCTL: umockdev_ioctl_client_complete(client, 0, 0); return TRUE;
    case USBDEVFS_SUBMITURB: {
      UMockdevIoctlData* u = umockdev_ioctl_data_resolve(arg, 0, sizeof(usbdevfs_urb), &err);
      if (!u) return FALSE;
      usbdevfs_urb* urb = urb_of(u);
      Urb rec;
      rec.type = urb->type;
      rec.endpoint = urb->endpoint;
      rec.length = urb->buffer_length;
      rec.urb = static_cast<UMockdevIoctlData*>(g_object_ref(u));
      if (urb->buffer_length > 0) {
        UMockdevIoctlData* b = umockdev_ioctl_data_resolve(
            u, offsetof(usbdevfs_urb, buffer), static_cast<gsize>(urb->buffer_length), &err);
        if (b) rec.buffer = static_cast<UMockdevIoctlData*>(g_object_ref(b));
      }
      if (rec.type == USBDEVFS_URB_TYPE_CONTROL) {
        // Setup packet first; vendor request 0x01 IN returns the serial,
        // other IN requests stall, anything OUT is captured.
        const std::uint8_t* setup = rec.buffer->data;
        const bool in = setup[0] & 0x80;
        const int wlen = setup[6] | (setup[7] << 8);
        if (in && setup[1] != 0x01) {
          dev->set_result(rec, {}, -EPIPE);
        } else if (in) {
          std::vector<std::uint8_t> reply(dev->serial.begin(), dev->serial.end());
          reply.resize(std::min<std::size_t>(reply.size(), static_cast<std::size_t>(wlen)));
          dev->set_result(rec, reply, 0, 8);
        } else {
          dev->control_outs.emplace_back(rec.buffer->data, rec.buffer->data + 8 + wlen);
          dev->ready.emplace_back(rec, 0);
          urb_of(rec.urb)->actual_length = wlen;
        }
      } else if (!(rec.endpoint & 0x80)) {
        dev->bulk_out.emplace_back(rec.buffer->data, rec.buffer->data + rec.length);
        urb_of(rec.urb)->actual_length = rec.length;
        dev->ready.emplace_back(rec, 0);
      } else {
        dev->pending.push_back(rec);
        dev->match_locked();
      }
      umockdev_ioctl_client_complete(client, 0, 0);
      return TRUE;
    }
    case USBDEVFS_REAPURB:
    case USBDEVFS_REAPURBNDELAY: {
      if (dev->ready.empty()) {
        umockdev_ioctl_client_complete(client, -1, EAGAIN);
        return TRUE;
      }
      auto [rec, status] = dev->ready.front();
      dev->ready.pop_front();
      UMockdevIoctlData* slot = umockdev_ioctl_data_resolve(arg, 0, sizeof(void*), &err);
      if (!slot) return FALSE;
      // Write status back (update() also marks the block for flushing).
      usbdevfs_urb copy{};
      std::memcpy(&copy, rec.urb->data, sizeof copy);
      copy.status = status;
      umockdev_ioctl_data_update(rec.urb, 0, reinterpret_cast<guint8*>(&copy),
                                 static_cast<gint>(sizeof copy));
      umockdev_ioctl_data_set_ptr(slot, 0, rec.urb);
      g_object_unref(rec.urb);
      if (rec.buffer) g_object_unref(rec.buffer);
      umockdev_ioctl_client_complete(client, 0, 0);
      return TRUE;
    }
    case USBDEVFS_DISCARDURB: {
      const gulong addr = *reinterpret_cast<gulong*>(arg->data);
      for (auto it = dev->pending.begin(); it != dev->pending.end(); ++it) {
        if (it->urb->client_addr == addr) {
          dev->ready.emplace_back(*it, -ENOENT);
          dev->pending.erase(it);
          umockdev_ioctl_client_complete(client, 0, 0);
          return TRUE;
        }
      }
      umockdev_ioctl_client_complete(client, -1, EINVAL);
      return TRUE;
    }
    default: umockdev_ioctl_client_complete(client, -1, ENOTTY); return TRUE;
  }
}

class UmockdevUsbTestbed : public test_support::UsbTestbed {
 public:
  UmockdevUsbTestbed() : tb_(umockdev_testbed_new()) {}
  ~UmockdevUsbTestbed() override {
    for (auto& d : devs_) {
      std::lock_guard lock(d->m);
      for (auto& u : d->pending) {
        g_object_unref(u.urb);
        if (u.buffer) g_object_unref(u.buffer);
      }
      for (auto& [u, s] : d->ready) {
        g_object_unref(u.urb);
        if (u.buffer) g_object_unref(u.buffer);
      }
      d->pending.clear();
      d->ready.clear();
    }
    g_object_unref(tb_);
    for (auto& d : devs_)
      if (d->handler) g_object_unref(d->handler);
  }

  // Devices go to ports 1-2, 1-3, ... with addresses 2, 3, ...
  MockUsb& add(const std::string& serial) override {
    const int n = static_cast<int>(devs_.size()) + 2;
    devs_.push_back(std::make_unique<MockUsb>(*this, "1-" + std::to_string(n), serial, n));
    plug(*devs_.back());
    return *devs_.back();
  }
  std::uint16_t bulk_max_packet() const override { return 64; }
  ConnectionOptions options(std::string name, DeviceMatcher matcher) const override {
    return test_support::quick_options(std::move(name), std::move(matcher), 100ms);
  }
  std::chrono::milliseconds short_watchdog() const override { return 100ms; }
  std::size_t harness_fds() const override { return test::umockdev_ioctl_connection_fds(); }

  void plug(MockUsb& d) {
    if (!d.handler) {
      d.handler = umockdev_ioctl_base_new();
      g_signal_connect(d.handler, "handle-ioctl", G_CALLBACK(on_ioctl), &d);
    }
    {
      std::lock_guard lock(d.m);
      d.unplugged = false;
      // URBs of a client that saw the disconnect are gone with it.
      for (auto& [u, st] : d.ready) {
        g_object_unref(u.urb);
        if (u.buffer) g_object_unref(u.buffer);
      }
      d.ready.clear();
    }
    char num[8];
    std::snprintf(num, sizeof num, "%03d", d.devnum);
    const std::string node = std::string("/dev/bus/usb/001/") + num;
    GError* err = nullptr;
    // The node of the previous plug kept answering ENODEV to the client
    // that still had it open; that client is gone now. Each attached node
    // holds a listening socket: detach it, so replugs do not pile them up.
    if (const auto old = node_.find(&d); old != node_.end()) {
      umockdev_testbed_detach_ioctl(tb_, old->second.c_str(), &err);
      if (err) g_clear_error(&err);
    }
    ASSERT_TRUE(umockdev_testbed_attach_ioctl(tb_, node.c_str(), d.handler, &err))
        << (err ? err->message : "");
    const std::string sys = "/devices/pci0000:00/0000:00:14.0/usb1/" + d.name;
    const std::string desc =
        "P: " + sys + "\nN: bus/usb/001/" + num + "=" + test::umockdev_hex(kDescriptors) +
        "\nE: DEVNAME=/dev/bus/usb/001/" + num +
        "\nE: SUBSYSTEM=usb\nE: DEVTYPE=usb_device\nE: BUSNUM=001\nE: DEVNUM=" + num +
        "\nA: busnum=1\nA: devnum=" + std::to_string(d.devnum) +
        "\nA: bConfigurationValue=1\nA: speed=480\nA: idVendor=2639\n"
        "A: idProduct=0017\nA: manufacturer=Xsens\nA: product=MTi-G-700\n"
        "A: serial=" +
        d.serial + "\nH: descriptors=" + test::umockdev_hex(kDescriptors) + "\n";
    ASSERT_TRUE(umockdev_testbed_add_from_string(tb_, desc.c_str(), &err))
        << (err ? err->message : "");
    sys_[&d] = "/sys" + sys;
    node_[&d] = node;
  }

  void unplug(MockUsb& d) {
    {
      std::lock_guard lock(d.m);
      d.unplugged = true;
      for (auto& u : d.pending) d.ready.emplace_back(u, -ESHUTDOWN);
      d.pending.clear();
    }
    // The handler stays attached and answers ENODEV, as usbfs does for a
    // disconnected device. remove_device() sends no uevent by itself.
    umockdev_testbed_uevent(tb_, sys_[&d].c_str(), "remove");
    umockdev_testbed_remove_device(tb_, sys_[&d].c_str());
  }

 private:
  UMockdevTestbed* tb_;
  std::vector<std::unique_ptr<MockUsb>> devs_;
  std::map<MockUsb*, std::string> sys_;
  std::map<MockUsb*, std::string> node_;
};

void MockUsb::unplug() { tb.unplug(*this); }

// Another port, another address: same serial, same id. Addresses wrap
// below 128 as the kernel's do, so a storm of replugs stays valid.
void MockUsb::replug() {
  devnum += 10;
  if (devnum > 127) devnum -= 120;
  name = "1-" + std::to_string(devnum);
  tb.plug(*this);
}

using test_support::eventually;
using test_support::UsbTier;
using test_support::UsbTransport;

INSTANTIATE_TEST_SUITE_P(
    Umockdev, UsbTransport,
    ::testing::Values(UsbTier{
        "usbfs", test_support::make_testbed<test_support::UsbTestbed, UmockdevUsbTestbed>}),
    test_support::tier_name<UsbTier>);

TEST(UsbUmockdev, RunsUnderThePreload) { EXPECT_TRUE(test::umockdev_preloaded()); }

// Only the mock has two identical devices at once (the guest has one UDC).
TEST(UsbUmockdev, TwoIdenticalDevicesAreToldApartBySerial) {
  UmockdevUsbTestbed tb;
  tb.add("00A1");
  tb.add("00B2");
  auto be = UsbBackend::create();
  ASSERT_TRUE(be->ok()) << be->init_error()->message;
  auto devs = be->enumerate();
  ASSERT_EQ(devs.size(), 2U);
  std::map<std::string, DeviceInfo> by;
  for (auto& d : devs) by[d.serial] = d;
  ASSERT_TRUE(by.count("00A1") && by.count("00B2"));
  EXPECT_EQ(by["00A1"].path, "001:002");
  EXPECT_EQ(by["00B2"].path, "001:003");
  EXPECT_NE(by["00A1"].id, by["00B2"].id);
  EXPECT_EQ(by["00B2"].product, "MTi-G-700");
  EXPECT_EQ(by["00B2"].interface_number, 0);
  auto second = pick(devs, {accept_vid_pid(0x2639, 0x0017), 1});
  ASSERT_TRUE(second);
  EXPECT_EQ(second->serial, "00B2");
}

// The mock's device also has an interrupt IN endpoint and counts how
// libusb claimed it.
TEST(UsbUmockdev, InterruptInBesideBulkAndClaimDetachesFirst) {
  UmockdevUsbTestbed tb;
  auto& dev = tb.add("00A1");
  auto be = UsbBackend::create();
  auto devs = be->enumerate();
  ASSERT_EQ(devs.size(), 1U);
  auto opened = be->open(devs[0]);
  ASSERT_TRUE(opened.channel) << opened.error->message;
  auto* ch = dynamic_cast<UsbChannel*>(opened.channel.get());
  ASSERT_NE(ch, nullptr);
  ASSERT_EQ(ch->in_endpoints().size(), 2U);
  EXPECT_EQ(ch->in_endpoints()[0].address, 0x81);
  EXPECT_EQ(ch->in_endpoints()[1].address, 0x83);
  EXPECT_EQ(ch->in_endpoints()[1].type, 3);  // interrupt
  ASSERT_EQ(ch->out_endpoints().size(), 1U);
  EXPECT_EQ(ch->out_endpoints()[0].address, 0x02);
  {
    std::lock_guard lock(dev.m);
    EXPECT_EQ(dev.claims, 1);
    EXPECT_EQ(dev.disconnect_claims, 1);  // detach-kernel-driver + claim
  }
  dev.push(0x81, {0xFA, 0xFF, 0});
  dev.push(0x83, {1, 2, 3, 4, 5, 6, 7, 8});
  dev.push(0x81, {0xFA, 0xFF, 1});
  std::vector<Packet> got;
  const auto guard = std::chrono::steady_clock::now() + 20s;
  while (got.size() < 3 && std::chrono::steady_clock::now() < guard) {
    auto r = ch->read(20ms);
    if (r.status == ReadStatus::packet) got.push_back(std::move(r.packet));
    ASSERT_NE(r.status, ReadStatus::gone);
  }
  ASSERT_EQ(got.size(), 3U);
  int bulk = 0;
  for (auto& p : got) {
    EXPECT_EQ(p.kind, PacketKind::usb_in);
    if (p.endpoint == 0x81) {
      EXPECT_EQ(p.bytes.at(2), bulk++);
    } else {
      EXPECT_EQ(p.endpoint, 0x83);
      EXPECT_EQ(p.bytes, (std::vector<std::uint8_t>{1, 2, 3, 4, 5, 6, 7, 8}));
    }
  }
  EXPECT_EQ(bulk, 2);
  opened.channel.reset();  // cancels the in-flight URBs and releases
}

TEST(UsbUmockdev, OversizedShortAndStalledTransfersAreCountedNotFatal) {
  UmockdevUsbTestbed tb;
  auto& dev = tb.add("00A1");
  UsbOptions uo;
  uo.min_transfer_bytes = 2;
  auto be = UsbBackend::create(uo);
  Connection c(be, tb.options("imu-00A1", {accept_serial("00A1"), 0}));
  c.start();
  ASSERT_TRUE(eventually([&] { return c.stats().opens == 1; }));
  dev.push(0x81, {1, 2, 3});
  dev.push(0x81, std::vector<std::uint8_t>(100, 0xEE));  // > 64-byte URB: babble
  dev.push(0x81, {7});                                   // short
  {
    std::lock_guard lock(dev.m);
    dev.stall_next[0x81] = 1;
  }
  dev.push(0x81, {4, 5, 6});  // a URB stalls first, then this one arrives after clear-halt
  ASSERT_TRUE(eventually([&] { return c.stats().packets == 2; }));
  ASSERT_TRUE(eventually([&] { return c.stats().errors_total == 3; }));
  c.stop();
  auto s = c.stats();
  EXPECT_EQ(s.error_count(ErrorKind::oversized), 1U);
  EXPECT_EQ(s.error_count(ErrorKind::short_read), 1U);
  EXPECT_EQ(s.error_count(ErrorKind::io), 1U);  // the stall
  EXPECT_EQ(s.opens, 1U);
  std::lock_guard lock(dev.m);
  EXPECT_GE(dev.clear_halts, 1);
}

}  // namespace
}  // namespace demtrack::drivers
