// The one pipeline every source feeds — live transports, simulated
// devices and replayed recordings alike: packets in, decoded by each
// device's codec (chosen by its profile), fused into one Frame per output
// tick.
//
// Devices are configured as *slots* ("right_glove", "left_forearm_imu"):
// a slot names a profile (codec, options, where the channels sit on the
// body). A live device is attached to a slot under its stable id
// (drivers/device_info.hpp) when it appears and detached when it goes;
// samples reach the fuser under the slot's name, so bindings and
// calibration survive re-plugging and do not depend on serial numbers.
//
// Output clock (deterministic): ticks are the multiples of the output
// period in CLOCK_MONOTONIC ns. push(p) first emits every tick T < p.t_ns
// not yet emitted, then decodes p; advance_to(t) emits every tick T ≤ t.
// A frame at T therefore sees exactly the packets with t_ns ≤ T that were
// pushed in time order, so the same packet sequence gives bit-identical
// frames however fast it is fed (replay at any speed, golden tests). The
// first tick is the first multiple of the period at or after the first
// packet (or advance_to).
//
// Calibration runs in the same clock: start_calibration(plan, t) steps
// through the plan at the ticks, so a recorded "calibration started at t"
// event replays identically.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "devices/decoder.hpp"
#include "devices/profiles/device_profile.hpp"
#include "drivers/packet.hpp"
#include "fusion/calibration_procedure.hpp"
#include "fusion/fuser.hpp"

namespace demtrack {

/// One configured device.
struct PipelineDevice {
  std::string slot;       ///< logical name, unique in the configuration
  DeviceProfile profile;  ///< codec, codec options, channels → body (segment overrides applied)
  /// HID devices with the "hid-sensor" codec: the device's report
  /// descriptor (the layout is parsed from it at attach()). Others: empty.
  std::vector<std::uint8_t> report_descriptor;
};

struct PipelineConfig {
  skel::BodyMeasurements body;
  std::vector<PipelineDevice> devices;
  fusion::DegradePolicy degrade;
  bool joint_limits = true;
  bool joint_heading = true;                  ///< fusion::FuserConfig::joint_heading_constraints
  std::int64_t output_period_ns = 1'000'000;  ///< 1 kHz; 1 ms … 1 s
  /// How long after its time a frame falls due, ns (0 … 1 s): a packet at
  /// t makes the ticks before t − output_delay_ns due, advance_to(t) those
  /// at or before it. 0 gives the lowest latency, each tracker's value
  /// predicted past its newest sample; a delay of one sample period (plus
  /// transport jitter) lets every tracker's sample after the tick arrive
  /// first, so the frame interpolates, and its rates lag the motion by
  /// none of a sample's age.
  std::int64_t output_delay_ns = 0;
  /// Calibration in force at start (e.g. loaded from the user's file);
  /// its imus must match the IMU bindings derived from `devices`.
  std::optional<fusion::BodyCalibration> body_calibration;
};

/// Per-slot counters and state, for status views and the events channel.
struct PipelineDeviceStatus {
  std::string slot;
  std::string codec;
  std::string device_id;  ///< the attached device; empty when none
  bool attached = false;
  std::uint64_t packets = 0;
  std::uint64_t samples = 0;
  std::int64_t last_packet_ns = 0;  ///< 0 before the first packet
  /// Packets at or before an already emitted tick (PipelineCounters::late_packets, per slot).
  std::uint64_t late_packets = 0;
  DecodeErrors errors;  ///< of the current decoder plus all earlier ones
};

struct PipelineCounters {
  std::uint64_t packets = 0;
  std::uint64_t unknown_device_packets = 0;  ///< device id not attached to any slot
  /// t_ns at or before an already emitted tick, so that frame missed it
  /// (still decoded; counted only for attached devices)
  std::uint64_t late_packets = 0;
  std::uint64_t frames = 0;
  /// Times the output clock skipped a gap of more than kMaxTickGapNs
  /// (devices/pipeline/pipeline_clock.hpp) instead of filling it with frames.
  std::uint64_t clock_jumps = 0;
};

/// Takes each output tick's tracker values instead of a frame, for frame
/// assembly elsewhere (replay as fast as possible assembles on a second
/// thread: sim/recording/frame_worker.hpp). The receiver assembles them in tick
/// order with Pipeline::fuser().assembler(), which the pipeline does not
/// touch while a receiver is set.
class FrameInputsReceiver {
 public:
  virtual ~FrameInputsReceiver() = default;
  /// Where the next tick's inputs go; valid until commit().
  virtual fusion::FrameInputs& slot() = 0;
  /// The inputs in slot() are complete.
  virtual void commit() = 0;
};

class Pipeline {
 public:
  using FrameCallback = std::function<void(const fusion::Frame&)>;

  /// Checks the configuration (unique slots, known codecs, segment and
  /// joint names that map onto the skeleton, a valid period, body
  /// measurements) and builds the fuser. nullptr with `error` set (one
  /// line naming the slot and what is wrong) when it is invalid.
  static std::unique_ptr<Pipeline> create(PipelineConfig config, std::string& error);

  /// Attaches a device (stable id) to a slot with a fresh decoder; a
  /// device already attached elsewhere is moved. Error text for an
  /// unknown slot or a decoder that cannot be built (e.g. a bad HID
  /// descriptor).
  std::optional<std::string> attach(std::string_view slot, const std::string& device_id);
  /// The same for a HID device whose report descriptor is only known once
  /// it appears: replaces the slot's PipelineDevice::report_descriptor
  /// first (kept for later re-attaches).
  std::optional<std::string> attach(std::string_view slot, const std::string& device_id,
                                    std::vector<std::uint8_t> report_descriptor);
  void detach(const std::string& device_id);

  /// Emits pending ticks before p.t_ns, then decodes p into the fuser.
  void push(const Packet& p, const FrameCallback& on_frame);
  /// Emits every pending tick ≤ t_ns.
  void advance_to(std::int64_t t_ns, const FrameCallback& on_frame);

  /// Starts a calibration plan at t_ns (replaces one in progress).
  void start_calibration(fusion::CalibrationPlan plan, std::int64_t t_ns);
  /// The running (or last finished) calibration; nullptr if none started.
  const fusion::CalibrationProcedure* calibration() const;

  /// Observer of every decoded sample (after the slot rename), e.g. for
  /// the recording's decoded-sample channels. Not owned; may be null.
  void set_sample_observer(SampleSink* observer);

  /// While set, ticks go to `receiver` (sampled trackers) and the
  /// FrameCallbacks of push() and advance_to() are not called. Not owned;
  /// nullptr = assemble and call back here (the default).
  void set_frame_inputs_receiver(FrameInputsReceiver* receiver);

  fusion::Fuser& fuser();
  const fusion::Fuser& fuser() const;
  const PipelineConfig& config() const;
  const std::vector<PipelineDeviceStatus>& devices() const;
  const PipelineCounters& counters() const;

  ~Pipeline();
  Pipeline(const Pipeline&) = delete;
  Pipeline& operator=(const Pipeline&) = delete;

 private:
  struct Impl;
  explicit Pipeline(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

/// The skeleton joint a profile's body segment name drives ("left_hand" →
/// the left wrist, "pelvis" → hips); nullopt for segments the skeleton
/// has no joint for ("head").
std::optional<skel::JointIndex> segment_joint(std::string_view segment);

/// Builds the decoder a profile names. nullptr with `error` set when the
/// codec is unknown or its options (descriptor, DBC) are unusable.
std::unique_ptr<Decoder> make_decoder(const PipelineDevice& device, std::string& error);

}  // namespace demtrack
