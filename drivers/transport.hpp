// The one small interface every transport implements. A DeviceBackend
// discovers and opens devices of one kind (HID, USB, CAN, fake); a
// DeviceChannel is one opened device that yields Packets and accepts
// writes. Connection (connection.hpp) drives both with a reader thread, a
// state machine, a watchdog and reconnect, so live, replayed and simulated
// sources all reach the pipeline the same way.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <vector>

#include "drivers/device_info.hpp"
#include "drivers/packet.hpp"
#include "drivers/transport_error.hpp"

namespace demtrack::drivers {

/// What a single DeviceChannel::read() produced.
enum class ReadStatus : std::uint8_t {
  packet = 0,  ///< `packet` holds one read (t_ns set; device_id/seq are set by Connection)
  timeout,     ///< nothing within the timeout; the device is still there
  error,       ///< a bad read (short, oversized, garbage, overflow...): counted, not fatal
  gone,        ///< the device disappeared or the channel is unusable: close and reopen
  status,      ///< no data, but a device status change (e.g. CAN bus-off) in `error`
};

struct ReadResult {
  ReadStatus status = ReadStatus::timeout;
  Packet packet;  ///< valid when status == packet
  /// Set for error/gone/status. May also accompany a packet (a CAN error
  /// frame is delivered as a PacketKind::can_error packet *and* counted).
  std::optional<TransportError> error;
  /// Non-empty when the device's status changed in a way worth an event
  /// (CAN: "error passive", "bus-off", "restarted"); repeated identical
  /// error frames leave it empty so the log is not flooded.
  std::string status_change;
  /// The packet was stamped in user space because the transport gave no
  /// kernel timestamp (counted in DeviceStats::timestamp_fallbacks).
  bool timestamp_fallback = false;
};

/// What a write asks the device to do.
enum class Request : std::uint8_t {
  hid_output = 0,   ///< hid_write(): byte 0 = report id (0 if unnumbered)
  hid_set_feature,  ///< hid_send_feature_report(): byte 0 = report id
  hid_get_feature,  ///< hid_get_feature_report(): `data` = [report id], `length` = max bytes incl.
                    ///< id
  usb_out,          ///< interrupt/bulk OUT transfer on `endpoint`
  usb_control,      ///< control transfer; IN when bit 7 of `bm_request_type` is set
  can_frame,        ///< one CAN (or CAN FD when `can_fd`) frame
};

/// A host-to-device message (or a request that reads back, e.g. a feature
/// report or a control IN transfer).
struct OutMessage {
  Request request = Request::hid_output;
  std::vector<std::uint8_t> data;
  /// Bytes to read back for hid_get_feature / control IN.
  std::uint16_t length = 0;
  std::uint8_t endpoint = 0;  ///< usb_out: endpoint address (bit 7 clear)
  std::uint8_t bm_request_type = 0;
  std::uint8_t b_request = 0;
  std::uint16_t w_value = 0;
  std::uint16_t w_index = 0;
  std::uint32_t can_id = 0;  ///< Linux can_id incl. kCanEffFlag/kCanRtrFlag
  bool can_fd = false;
  std::uint8_t can_flags = 0;  ///< CAN FD flags (BRS 0x01)
  /// 0 = the transport's default timeout.
  std::chrono::milliseconds timeout{0};
};

struct WriteResult {
  std::optional<TransportError> error;  ///< nullopt on success
  std::vector<std::uint8_t> data;       ///< bytes read back (get feature, control IN)
  std::size_t transferred = 0;          ///< bytes written (OUT) or read back (IN)
  bool ok() const { return !error.has_value(); }
};

/// One opened device. read() is called from one reader thread; write() may
/// be called from any thread concurrently with read(). Destruction closes
/// the device and releases everything.
class DeviceChannel {
 public:
  virtual ~DeviceChannel() = default;
  DeviceChannel() = default;
  DeviceChannel(const DeviceChannel&) = delete;
  DeviceChannel& operator=(const DeviceChannel&) = delete;

  virtual const DeviceInfo& info() const = 0;
  /// Blocks for at most `timeout` and returns one result.
  virtual ReadResult read(std::chrono::nanoseconds timeout) = 0;
  virtual WriteResult write(const OutMessage& msg) = 0;
  /// Cheap check whether the device still exists (the node, the interface);
  /// the watchdog calls it when the stream stalls, so a removal that the
  /// read path cannot see is still noticed.
  virtual bool present() const { return true; }
};

/// Discovers and opens devices of one transport.
class DeviceBackend {
 public:
  virtual ~DeviceBackend() = default;
  DeviceBackend() = default;
  DeviceBackend(const DeviceBackend&) = delete;
  DeviceBackend& operator=(const DeviceBackend&) = delete;

  virtual Transport transport() const = 0;
  /// All devices present now, with ids built (make_device_id()).
  virtual std::vector<DeviceInfo> enumerate() = 0;
  /// Opens one device; on failure `error` says why (busy, permission...).
  struct OpenResult {
    std::unique_ptr<DeviceChannel> channel;
    std::optional<TransportError> error;
  };
  virtual OpenResult open(const DeviceInfo& device) = 0;

  /// Hotplug: `cb` is called (from the backend's event thread) when a
  /// device arrives or leaves, so a Connection waiting in back-off retries
  /// at once. Returns a token for unsubscribe_hotplug(); backends without
  /// hotplug return 0 and never call back (Connection then polls at its
  /// back-off rate).
  using HotplugCallback = std::function<void()>;
  // By value: a backend keeps the callback (moves it into its list).
  // NOLINTNEXTLINE(performance-unnecessary-value-param)
  virtual std::uint64_t subscribe_hotplug(HotplugCallback cb) {
    (void)cb;
    return 0;
  }
  virtual void unsubscribe_hotplug(std::uint64_t token) { (void)token; }
};

/// CLOCK_MONOTONIC now, in ns: the pipeline's clock.
std::int64_t monotonic_ns();

}  // namespace demtrack::drivers
