// The start sequence of a live Xsens MTi on direct USB. An MTi powers up
// in config mode, or measuring with whatever output configuration it last
// stored, so before its data reaches the pipeline the live source drives
// it through xbus::Configurator (GoToConfig → SetOutputConfiguration with
// the profile's [[xbus.output]] → GoToMeasurement):
//
//   - commands are framed (devices/xbus/xbus_frame.hpp) and written as usb_out
//     on the profile's OUT endpoint through the caller's writer;
//   - the device's replies are found in its IN packets (the same byte
//     stream that carries MTData2) with a StreamReassembler of its own;
//     MTData2 that arrives meanwhile is counted and dropped, never decoded
//     as if it had the wanted configuration;
//   - poll() at the pump's cadence handles reply timeouts and resends;
//   - once measuring, the packet holding GoToMeasurementAck and everything
//     after it go to the decoder (which ignores acks), so no MTData2 of the
//     new configuration is lost.
//
// A failed sequence (device error, no reply after the resends, a write
// that fails) leaves the device open and unused; the setup starts again
// after a back-off (doubled per consecutive failure, capped), because
// reopening the USB device would not change the MTi's answer, while a
// transient failure (a command lost in a busy stream) deserves another
// try. A failure is reported when its text differs from the previous one,
// so a unit that keeps refusing does not flood the log; every failure is
// counted. Unplugging restarts everything from a fresh begin().
//
// Plain logic on the caller's thread and clock (CLOCK_MONOTONIC ns), no
// threads of its own: the live source's pump drives it.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include "devices/decoder.hpp"
#include "devices/profiles/device_profile.hpp"
#include "devices/xbus/xbus_config.hpp"
#include "devices/xbus/xbus_frame.hpp"
#include "drivers/packet.hpp"
#include "drivers/transport.hpp"

namespace demtrack::daemon {

/// True when a live device of `profile` needs the start sequence: codec
/// "xbus" over USB with xbus.setup = "configure". Gloves, HID sensors,
/// CAN MTis (configured over their Xbus port, not over CAN) and units whose
/// profile says setup = "none" attach as soon as they open.
bool needs_xbus_setup(const DeviceProfile& profile);

struct XbusSetupOptions {
  xbus::ConfiguratorOptions configurator;  ///< reply timeout and resends per command
  /// Timeout of one usb_out transfer. Bounds how long a stuck write holds
  /// the pump (which serves only this device while it is set up).
  std::chrono::milliseconds write_timeout{100};
  /// Back-off before a failed sequence starts again: initial, doubled per
  /// consecutive failure, capped.
  std::chrono::nanoseconds retry_initial = std::chrono::milliseconds(50);
  std::chrono::nanoseconds retry_max = std::chrono::seconds(2);
};

class XbusDeviceSetup {
 public:
  /// Sends one host-to-device message (Connection::write).
  using Writer = std::function<drivers::WriteResult(const drivers::OutMessage&)>;

  enum class State : std::uint8_t {
    idle,       ///< no device, or cancelled
    running,    ///< the sequence is under way
    measuring,  ///< done: the device streams the wanted configuration
    failed,     ///< waiting for the retry (retry_at_ns())
  };

  /// What a call changed, for the caller's events.
  struct Outcome {
    enum class Kind : std::uint8_t { none, measuring, failed };
    Kind kind = Kind::none;
    /// "xbus setup: measuring, 8 outputs configured" or "xbus setup: device
    /// error 0x21 (invalid parameter) in reply to SetOutputConfiguration (0xc0)".
    std::string message;
    /// False for a failure with the same text as the previous one.
    bool report = false;
  };

  struct Counters {
    std::uint64_t sequences = 0;        ///< begin()s, retries included
    std::uint64_t failures = 0;         ///< sequences that failed
    std::uint64_t ignored_mtdata2 = 0;  ///< MTData2 messages seen before measuring
    std::uint64_t dropped_packets = 0;  ///< IN packets consumed by the setup
    std::uint64_t commands_written = 0;
  };

  XbusDeviceSetup(xbus::OutputConfiguration wanted, std::uint8_t out_endpoint,
                  XbusSetupOptions options, Writer writer);

  /// Starts a fresh sequence for a just-opened device (forgets the earlier
  /// one and the failure back-off). Fails at once only if the write fails.
  Outcome begin(std::int64_t now_ns);
  /// Consumes one packet the device sent while running. measuring: this
  /// packet holds the GoToMeasurementAck; pass it, and all later packets,
  /// to the decoder. Packets in any other state are dropped (counted).
  Outcome on_packet(const Packet& packet, std::int64_t now_ns);
  /// Timeouts and resends while running; the retry once the back-off of a
  /// failure has passed.
  Outcome poll(std::int64_t now_ns);
  /// The device went away: back to idle.
  void cancel();

  State state() const { return state_; }
  /// When a failed sequence starts again (valid in State::failed).
  std::int64_t retry_at_ns() const { return retry_at_ns_; }
  const Counters& counters() const { return counters_; }
  /// Framing errors of the reply stream (bad checksums, junk).
  const DecodeErrors& framing_errors() const { return errors_; }
  /// The configuration the device echoed (valid once measuring).
  const xbus::OutputConfiguration& accepted_configuration() const;

 private:
  Outcome restart(std::int64_t now_ns);  // a new sequence, keeping the failure back-off
  Outcome flush(std::int64_t now_ns);    // writes what the configurator queued
  Outcome fail(std::string why, std::int64_t now_ns);
  std::int64_t next_backoff_ns();

  xbus::OutputConfiguration wanted_;
  std::uint8_t out_endpoint_;
  XbusSetupOptions options_;
  Writer writer_;
  State state_ = State::idle;
  std::optional<xbus::Configurator> configurator_;
  DecodeErrors errors_;
  xbus::StreamReassembler reassembler_{errors_};
  xbus::Message message_;
  std::int64_t retry_at_ns_ = 0;
  int consecutive_failures_ = 0;
  std::string last_failure_;
  Counters counters_;
};

std::string_view to_string(XbusDeviceSetup::State s);

}  // namespace demtrack::daemon
