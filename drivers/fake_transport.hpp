// An in-memory transport for the layers above (devices/, sim/, daemon/
// tests): scripted devices that stream packets at a fixed period and can
// be unplugged, stalled and corrupted at given packet counts, or by hand
// from the test at any time. Thread-safe.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "drivers/transport.hpp"

namespace demtrack::drivers {

/// Something that happens to a fake device when it has produced
/// `at_packet` packets (counted over the device's whole life, across
/// reopen).
struct FakeAction {
  enum class Kind : std::uint8_t {
    unplug,    ///< device disappears for `duration` (0 = until replug())
    stall,     ///< no packets for `duration`, device stays present
    corrupt,   ///< the next read is an error of `error_kind` instead of a packet
    fail_open  ///< the next `count` open attempts fail with `error_kind`
  };
  std::uint64_t at_packet = 0;
  Kind kind = Kind::stall;
  std::chrono::nanoseconds duration{0};
  ErrorKind error_kind = ErrorKind::garbage;
  std::uint32_t count = 1;
};

struct FakeDeviceSpec {
  DeviceInfo info;  ///< id is built with make_device_id() when empty
  /// Time between packets while streaming.
  std::chrono::nanoseconds period = std::chrono::milliseconds(1);
  /// Payload of packet n (n counts from 0 over the device's life). Default:
  /// 8 bytes, little-endian n.
  std::function<std::vector<std::uint8_t>(std::uint64_t n)> payload;
  std::vector<FakeAction> script;
  /// Stop producing after this many packets (0 = unlimited).
  std::uint64_t limit = 0;
  /// Devices that answer the host: called with every successful write;
  /// the chunks it returns are read back as packets (PacketKind of the
  /// transport), in order and ahead of the periodic stream, without
  /// counting as produced. Empty = writes are only recorded.
  std::function<std::vector<std::vector<std::uint8_t>>(const OutMessage& written)> on_write;
  /// Devices that go quiet on command (an MTi in config mode): while set
  /// and false, no periodic packets are produced (replies still are).
  std::function<bool()> streaming;
  // on_write, streaming and payload run under the backend's lock, one at a
  // time: they may share state without locking but must not call the
  // backend.
};

/// Channels it opens refer to the backend's state: keep the backend alive
/// while they exist (Connection does, by holding it in a shared_ptr).
class FakeBackend final : public DeviceBackend {
 public:
  explicit FakeBackend(Transport t = Transport::hid) : transport_(t) {}
  Transport transport() const override { return transport_; }
  std::vector<DeviceInfo> enumerate() override;
  OpenResult open(const DeviceInfo& device) override;
  std::uint64_t subscribe_hotplug(HotplugCallback cb) override;
  void unsubscribe_hotplug(std::uint64_t token) override;

  /// Adds (plugs in) a device; returns its id.
  std::string add(FakeDeviceSpec spec);
  /// Manual fault injection by id.
  void unplug(const std::string& id);
  void replug(const std::string& id);
  void stall(const std::string& id, bool stalled);
  void corrupt_next(const std::string& id, ErrorKind kind);
  /// Writes each device received (in order).
  std::vector<OutMessage> written(const std::string& id) const;
  /// Packets produced so far by the device.
  std::uint64_t produced(const std::string& id) const;
  std::uint64_t opens(const std::string& id) const;

  struct Device;  // internal; public for the channel implementation

 private:
  void notify();
  Transport transport_;
  mutable std::mutex mutex_;
  std::map<std::string, std::shared_ptr<Device>> devices_;
  std::map<std::uint64_t, HotplugCallback> listeners_;
  std::uint64_t next_token_ = 1;
};

}  // namespace demtrack::drivers
