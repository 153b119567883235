// The Xbus command sequence that starts streaming, host side and device
// side, as plain state machines: no threads, no clocks of their own. The
// caller passes the current CLOCK_MONOTONIC time, sends what they emit and
// feeds back what the device said, so every path (ack, error, timeout,
// retry) is testable deterministically.
//
//   host                          MTi
//   GoToConfig (0x30)       ->    <- GoToConfigAck (0x31)   (MTData2 may still arrive first)
//   SetOutputConfiguration  ->    <- OutputConfiguration (0xC1), the configuration as set
//   GoToMeasurement (0x10)  ->    <- GoToMeasurementAck (0x11)
//   any step                      <- Error (0x42, 1-byte code): the sequence fails
//
// Power-up and reset (MT Low-Level Communication Protocol): the device
// sends WakeUp (0x3E) on its own when it starts, and a Reset (0x40) is
// answered with ResetAck (0x41) before the restart that sends it. A host
// that answers WakeUp with WakeUpAck (0x3F) within 500 ms finds the device
// in config mode; otherwise it starts measuring with its stored
// configuration. The host never sends WakeUp itself.
//
//   host                          MTi
//   Reset (0x40)            ->    <- ResetAck (0x41)
//                                 <- WakeUp (0x3E)           (also at power-up)
//   WakeUpAck (0x3F)        ->    (config mode; no reply)
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "devices/xbus/xbus_frame.hpp"
#include "devices/xbus/xbus_mtdata2.hpp"

namespace demtrack::xbus {

/// Xbus error codes used here (Xsens result values).
namespace error_code {
inline constexpr std::uint8_t kInvalidPeriod = 0x03;
inline constexpr std::uint8_t kInvalidMessage = 0x04;
inline constexpr std::uint8_t kInvalidParameter = 0x21;
}  // namespace error_code

enum class ConfigState : std::uint8_t {
  idle,                  ///< start() not called yet
  going_to_config,       ///< GoToConfig sent, waiting for 0x31
  setting_output,        ///< SetOutputConfiguration sent, waiting for 0xC1
  going_to_measurement,  ///< GoToMeasurement sent, waiting for 0x11
  measuring,             ///< done: the device streams the configured output
  failed,                ///< see error()
};
std::string_view to_string(ConfigState s);

struct ConfiguratorOptions {
  /// How long after sending a command its reply may take, ns.
  std::int64_t reply_timeout_ns = 500'000'000;
  /// Resends of a command whose reply timed out before giving up. A
  /// streaming MTi may miss a GoToConfig among its own traffic.
  int retries = 2;
};

/// Host side: drives an MTi from any state into measurement with the
/// requested output configuration.
class Configurator {
 public:
  explicit Configurator(OutputConfiguration config, ConfiguratorOptions options = {});

  /// Starts (or restarts) the sequence: queues GoToConfig, sent at `now_ns`.
  void start(std::int64_t now_ns);
  /// Consumes one message from the device, received at `now_ns`. A WakeUp
  /// (the device restarted) is answered with WakeUpAck while the sequence
  /// runs, which leaves the device in config mode: the sequence goes on
  /// with SetOutputConfiguration (again, if it was already sent).
  void on_message(const Message& message, std::int64_t now_ns);
  /// Checks the reply timeout at `now_ns`: resends or fails.
  void poll(std::int64_t now_ns);
  /// Messages to send now, in order (the queue is emptied).
  std::vector<Message> take_outgoing();

  ConfigState state() const { return state_; }
  bool done() const { return state_ == ConfigState::measuring; }
  bool failed() const { return state_ == ConfigState::failed; }
  /// Why the sequence failed (empty otherwise), e.g. "device error 0x21
  /// (invalid parameter) in reply to SetOutputConfiguration (0xc0)".
  const std::string& error() const { return error_; }
  /// The device's error code when it answered with MID 0x42.
  std::optional<std::uint8_t> device_error_code() const { return device_error_; }
  /// The configuration the device echoed (valid once past setting_output).
  const OutputConfiguration& accepted_configuration() const { return accepted_; }
  /// Commands sent so far, resends included (WakeUpAcks are answers, not counted).
  int commands_sent() const { return commands_sent_; }
  /// WakeUp messages answered with WakeUpAck.
  int wakeups_answered() const { return wakeups_answered_; }

 private:
  void send(std::uint8_t mid, std::vector<std::uint8_t> data, ConfigState next, std::int64_t now);
  void fail(std::string why);

  OutputConfiguration requested_;
  OutputConfiguration accepted_;
  ConfiguratorOptions options_;
  ConfigState state_ = ConfigState::idle;
  Message pending_;  // the command awaiting its reply
  std::int64_t sent_ns_ = 0;
  int attempts_ = 0;
  int commands_sent_ = 0;
  int wakeups_answered_ = 0;
  std::vector<Message> outgoing_;
  std::string error_;
  std::optional<std::uint8_t> device_error_;
};

/// Device side, for simulated MTis and tests: answers the commands above
/// like an MTi and produces MTData2 in measurement mode.
class DeviceResponder {
 public:
  /// An MTi powers up measuring with its stored configuration.
  explicit DeviceResponder(OutputConfiguration stored = {}, bool measuring = true);

  /// Answers one host message, appending the replies to `replies`.
  /// Unknown MIDs (WakeUp among them: only the device sends it) and
  /// configuration commands outside config mode get Error 0x04 (invalid
  /// message); a malformed configuration gets 0x21. Reset is answered with
  /// ResetAck, then the restarted device's WakeUp; WakeUpAck while that
  /// WakeUp is unanswered puts the device in config mode (no reply).
  void on_host_message(const Message& message, std::vector<Message>& replies);
  /// Power-up: the device starts and sends WakeUp (returned), waiting for
  /// the host's WakeUpAck.
  Message power_up();
  /// The host let the WakeUp window (500 ms) pass without WakeUpAck: the
  /// device measures with its stored configuration. No-op otherwise.
  void wakeup_window_elapsed();
  /// A WakeUp was sent and neither answered nor timed out yet.
  bool awaiting_wakeup_ack() const { return awaiting_wakeup_ack_; }
  /// The MTData2 message for `sample` under the current configuration;
  /// nullopt in config mode or when the sample cannot be encoded (`error`).
  std::optional<Message> measurement(const ImuSample& sample, std::string& error) const;

  bool measuring() const { return measuring_; }
  const OutputConfiguration& configuration() const { return config_; }

  /// Fault injection: the next command with `mid` is answered with Error
  /// `code` instead of its reply.
  void fail_next(std::uint8_t mid, std::uint8_t code) { fail_mid_ = mid, fail_code_ = code; }
  /// Fault injection: the next `count` commands with `mid` are ignored.
  void ignore_next(std::uint8_t mid, int count = 1) { ignore_mid_ = mid, ignore_count_ = count; }

 private:
  OutputConfiguration config_;
  bool measuring_;
  bool awaiting_wakeup_ack_ = false;
  std::optional<std::uint8_t> fail_mid_;
  std::uint8_t fail_code_ = 0;
  std::optional<std::uint8_t> ignore_mid_;
  int ignore_count_ = 0;
};

}  // namespace demtrack::xbus
