// A snapshot of everything the daemon's status shows: the terminal view
// and the JSON status endpoint render this same struct
// (daemon/status/status_json.hpp, daemon/status/status_view.hpp); the station fills it
// (daemon/station/station.hpp). Plain data, copied out under a lock.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace demtrack::daemon {

struct DeviceStatus {
  std::string slot;
  std::string device_id;  ///< "" while not found
  std::string profile;
  std::string codec;
  /// "searching", "open", "streaming", "stalled", "gone", "reopening",
  /// "simulated", "replay" (drivers/connection_state.hpp names for live devices).
  std::string state;
  std::string reason;  ///< why it is in that state (last event), "" if none
  double rate_hz = 0;  ///< packets per second over the last second
  std::uint64_t packets = 0;
  /// Packets of this device lost on the way to the pipeline:
  /// drops_queue_full + drops_transport.
  std::uint64_t drops = 0;
  std::uint64_t drops_queue_full = 0;  ///< dropped (oldest first) by the station's packet queue
  std::uint64_t drops_transport = 0;   ///< dropped by the device's own read queue (live devices)
  /// Arrived after the frame of their time was sent (decoded, but that frame missed them).
  std::uint64_t late_packets = 0;
  std::uint64_t decode_errors = 0;
  std::string last_error;  ///< newest decode/transport error text
  double latency_ms = 0;   ///< mean packet t_ns → pipeline, last second
};

struct SideStatus {
  std::uint32_t joints_valid = 0;    ///< of that side's arm + hand joints
  std::uint32_t joints_tracked = 0;  ///< live data (not held/decayed/fixed)
  std::uint32_t joints_total = 0;
};

struct OutputStatus {
  std::string name;  ///< FrameSink::name()
  std::uint64_t frames = 0;
  std::uint64_t dropped = 0;  ///< dropped by the bounded queue in front of the sink
  std::uint64_t errors = 0;
  std::string last_error;
  /// Not sent because older than the maximum frame age (output.max_age_ms)
  /// when their turn came: after a stall the stream resumes at the present.
  std::uint64_t stale = 0;
  /// Datagram outputs: "not listening" while sends are refused (no
  /// receiver at the destination: a state, not an error), else "".
  std::string receiver;
  std::uint64_t refused = 0;  ///< sends refused so far (not in errors)
};

struct RecordingStatus {
  bool active = false;
  std::string path;
  std::uint64_t bytes = 0;
  std::uint64_t messages = 0;
  std::uint64_t dropped = 0;
  std::string error;  ///< why it stopped, "" while fine
};

/// One IMU's result once a calibration plan has ended.
struct CalibrationSegmentStatus {
  std::string slot;     ///< the IMU's pipeline slot
  std::string segment;  ///< the joint it drives ("left_forearm")
  bool calibrated = false;
  /// Quality of the multi-pose mounting solve (plans with two static body
  /// poses: two-pose, full): the largest angle, deg, between a measured
  /// direction and what the solved mounting predicts over the poses. NaN
  /// (JSON null) when not solved; `note` says why.
  double residual_deg = std::numeric_limits<double>::quiet_NaN();
  std::string note;
};

struct CalibrationStatusView {
  std::string state = "none";     ///< "none", "running", "done", "failed"
  std::string step;               ///< current step's instruction
  double progress = 0;            ///< of the current step, 0..1
  std::uint32_t step_number = 0;  ///< 1-based number of the current step (0 = none)
  std::uint32_t steps = 0;        ///< steps in the plan
  /// The pose the current step asks for, for pictures of it: "stand_still",
  /// "mag_rotation", "t_pose", "n_pose", "hand_open", "hand_grip",
  /// "hand_fist", "hand_spread", "elbow_flexion"; "" when none.
  std::string pose;
  double step_remaining_s = 0;  ///< of the current step, s
  std::vector<std::string> messages;
  /// Per IMU, its result once the plan has ended (empty while it runs).
  std::vector<CalibrationSegmentStatus> segments;
};

struct StationStatus {
  std::string version;
  std::string config_file;
  std::string source;  ///< "simulated", "live", "replay"
  std::int64_t now_ns = 0;
  double uptime_s = 0;
  double output_rate_hz = 0;  ///< configured
  std::uint64_t frames = 0;
  double frame_rate_hz = 0;            ///< measured over the last second
  double pipeline_latency_p50_us = 0;  ///< packet receive → frame handed to sinks
  double pipeline_latency_p99_us = 0;
  /// "running", or "stalled" while the pipeline thread has not come round
  /// its loop for a quarter of a second; the status is served from the
  /// main thread, so it stays live and says so.
  std::string pipeline_state = "running";
  double pipeline_stalled_s = 0;            ///< how long it has been stalled, s (0 while running)
  std::uint64_t packet_queue_capacity = 0;  ///< the sources → pipeline queue, packets
  std::uint64_t packet_queue_dropped = 0;   ///< dropped there (oldest first), all devices
  std::uint64_t late_packets = 0;           ///< all devices (DeviceStatus::late_packets)
  /// Frames older than the maximum frame age handed to no output (each
  /// output counts them in OutputStatus::stale too).
  std::uint64_t stale_frames = 0;
  std::vector<DeviceStatus> devices;
  std::array<SideStatus, 2> sides{};  ///< [left, right]
  std::vector<OutputStatus> outputs;
  RecordingStatus recording;
  CalibrationStatusView calibration;
};

}  // namespace demtrack::daemon
