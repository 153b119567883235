// Live devices as a station source: one drivers::Connection per
// configured [[device]] (found by its profile's match, narrowed by serial,
// interface and bus path), each with its reader thread, watchdog and
// back-off reconnect, plus a pump thread that moves the connection's
// packets into the station's inbox.
//
// Events: every connection transition becomes a SourceEvent for the slot
// (state = the connection state name, reason = "<cause>: <detail>"). A
// device that opens is attached under its stable id (with its HID report
// descriptor for "hid-sensor" slots); one that goes is detached. Nothing
// is attached at start: slots stay "searching" until their device appears
// (hotplug where the backend has it, else at the back-off rate).
//
// Xsens MTi on USB (daemon/station/xbus_device_setup.hpp): a slot whose profile
// needs the Xbus start sequence is not attached when it opens; its event
// says state "configuring", the pump writes the commands and reads the
// replies out of the device's packets (which meanwhile never reach the
// station), and attaches the slot once the device measures in the
// profile's output configuration. A failed sequence is an error event
// with state "setup_failed" and the reason ("xbus setup: device error
// 0x21 (invalid parameter) in reply to SetOutputConfiguration (0xc0)");
// the device stays open and the sequence is retried after a back-off.
// Unplugging restarts it from the beginning on the next open. No packet
// the device sent before it measured in the wanted configuration reaches
// the station: not the first ones after an open (read before the pump saw
// the open), nor what is still queued when it goes during the setup.
//
// Permission: an open refused with ErrorKind::permission_denied carries
// the permission hint (daemon/station/permission_hint.hpp) as its reason, marked
// as an error and logged once per device at error level.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "daemon/config/daemon_config.hpp"
#include "daemon/station/device_backends.hpp"
#include "daemon/station/station_source.hpp"
#include "daemon/station/xbus_device_setup.hpp"
#include "devices/pipeline/pipeline.hpp"
#include "drivers/connection.hpp"

namespace demtrack::daemon {

struct LiveSourceOptions {
  BackendFactory backend_factory;      ///< empty = the real hidapi/libusb/SocketCAN backends
  drivers::StateMachineOptions state;  ///< watchdog (stall_after) and back-off
  std::chrono::nanoseconds read_slice = std::chrono::milliseconds(20);
  std::size_t queue_capacity = 1024;  ///< per device, drop-oldest
  /// The report descriptor of a just-opened HID device of a "hid-sensor"
  /// slot. Empty = read it from the hidraw node (HIDIOCGRDESC, else sysfs).
  std::function<std::vector<std::uint8_t>(const drivers::DeviceInfo&)> report_descriptor;
  /// The Xbus start sequence of MTi slots (timeouts, resends, retry back-off).
  XbusSetupOptions xbus_setup;
};

class LiveSource final : public StationSource {
 public:
  /// `devices`: the configuration's [[device]] list; `pipeline`: the
  /// PipelineConfig built from it (to_pipeline_config: resolved profiles
  /// with the narrowed match). nullptr with `error` when a device has no
  /// slot in `pipeline`.
  static std::unique_ptr<LiveSource> create(const std::vector<LiveDeviceConfig>& devices,
                                            const PipelineConfig& pipeline,
                                            LiveSourceOptions options, std::string& error);
  ~LiveSource() override;  ///< stop()
  LiveSource(const LiveSource&) = delete;
  LiveSource& operator=(const LiveSource&) = delete;

  std::string_view kind() const override { return "live"; }
  /// None: devices attach when they open.
  std::vector<std::pair<std::string, std::string>> initial_attachments() const override {
    return {};
  }
  void start(SourceOutput& out, std::int64_t start_ns) override;
  /// Stops every connection (each within about one read_slice) and joins
  /// the pumps after they delivered what was read. Idempotent.
  void stop() override;
  /// No virtual clock: does nothing.
  void produce_until(std::int64_t /*t_ns*/, SourceOutput& /*out*/) override {}

  /// One configured device, for status and tests.
  struct SlotView {
    std::string slot;
    std::string matcher;                 ///< what it looks for ("transport=hid & vid=5d70 & ...")
    std::string device_id;               ///< last opened device; empty before
    bool available = true;               ///< false when its transport's backend could not start
    drivers::DeviceStatsSnapshot stats;  ///< transport counters (zero before start)
    bool needs_setup = false;            ///< runs the Xbus start sequence when it opens
    /// The start sequence's state ("idle", "running", "measuring", "failed")
    /// and counters; meaningful when needs_setup.
    std::string setup_state;
    XbusDeviceSetup::Counters setup;
  };
  std::vector<SlotView> slots() const;

 private:
  struct Device;
  struct SetupView;
  class SlotBackend;
  LiveSource() = default;
  void on_connection_event(Device& d, const drivers::ConnectionEvent& ev);
  void pump(Device& d);
  // The pump's side of the Xbus start sequence (slots with a setup).
  bool sync_setup(Device& d, SetupView& v);
  bool setup_consumes(Device& d, SetupView& v, const Packet& p);
  void apply_outcome(Device& d, const SetupView& v, const XbusDeviceSetup::Outcome& o);

  LiveSourceOptions options_;
  std::vector<std::unique_ptr<Device>> devices_;
  SourceOutput* out_ = nullptr;
  std::atomic<bool> stopping_{false};
  bool started_ = false;
};

}  // namespace demtrack::daemon
