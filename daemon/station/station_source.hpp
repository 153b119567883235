// What feeds the station: a simulated trainee, live devices or (through
// sim/recording/replay_source.hpp) a recording. A source produces Packets and
// device events; the station's pipeline thread consumes both in order.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "drivers/packet.hpp"
#include "fusion/calibration_procedure.hpp"

namespace demtrack::daemon {

/// A device state change, for the log, the status and /events.
struct SourceEvent {
  enum class Action : std::uint8_t { none = 0, attach, detach };
  std::string slot;
  std::string device_id;
  std::string state;      ///< DeviceStatus::state vocabulary ("streaming", "gone", ...)
  std::string reason;     ///< why (the transition's cause and detail)
  std::int64_t t_ns = 0;  ///< CLOCK_MONOTONIC ns
  Action action = Action::none;
  bool error = false;  ///< an error rather than a state change
  /// The source has logged it already (a permission refusal, at error
  /// level with its fix): the station records it but does not log it
  /// a second time.
  bool logged = false;
  /// HID devices: the report descriptor read at open (attach only).
  std::vector<std::uint8_t> report_descriptor;
  /// A calibration plan that starts at t_ns (a replayed recording's
  /// calibration event); slot and device_id are then not a device's.
  std::optional<fusion::CalibrationPlan> calibration;
};

/// Where a source delivers. Called from the source's threads (realtime)
/// or the caller's (virtual clock); must not block.
class SourceOutput {
 public:
  virtual ~SourceOutput() = default;
  virtual void packet(Packet&& p) = 0;
  virtual void event(SourceEvent&& e) = 0;
};

class StationSource {
 public:
  virtual ~StationSource() = default;
  /// "simulated", "live", "replay" (StationStatus::source).
  virtual std::string_view kind() const = 0;
  /// slot → device id to attach before the first packet.
  virtual std::vector<std::pair<std::string, std::string>> initial_attachments() const = 0;
  /// Realtime: starts the source's threads, which deliver into `out`
  /// until stop(). `start_ns` is the station's start (CLOCK_MONOTONIC).
  virtual void start(SourceOutput& out, std::int64_t start_ns) = 0;
  virtual void stop() = 0;
  /// Virtual clock: delivers everything up to t_ns now, on the caller's
  /// thread. Sources without a virtual clock (live) do nothing.
  virtual void produce_until(std::int64_t t_ns, SourceOutput& out) = 0;
};

}  // namespace demtrack::daemon
