// demtrack's recording conventions on top of the MCAP writer: which
// channels a session has, how each message is encoded, and where the
// configuration in force is kept, so a recording replays without the
// original files.
//
// Channels (topics). Log and publish times are wall-clock ns
// (CLOCK_REALTIME, so tools show the date of the session): the record's
// CLOCK_MONOTONIC time + an offset fixed when the recording starts
// (metadata "demtrack.clock": monotonic_ns, realtime_ns read together).
// Every message carries its CLOCK_MONOTONIC time itself, which is what
// replay and the commands use.
//   /devices/<device_id>/packets  raw Packets, encoding "demtrack.packet.v1" (their bytes)
//                                 channel metadata: device_id, transport, codec (+ profile)
//   /devices/<device_id>/imu      decoded ImuSamples, protobuf demtrack.msg.ImuSample
//   /devices/<device_id>/glove    decoded GloveSamples, protobuf demtrack.msg.GloveSample
//   /frames                       output frames, protobuf demtrack.msg.Frame
//   /ground_truth                 simulated truth, protobuf demtrack.msg.Frame
//   /events                       daemon events, protobuf demtrack.msg.Event
//   /tf                           joint frames, protobuf foxglove.FrameTransforms
//   /agent/bones                  the Agent's bones as lines and joint spheres in
//                                 "world", protobuf foxglove.SceneUpdate
//   /agent/root_pose              the root joint's (hips') pose in "world",
//                                 protobuf foxglove.PoseInFrame
// Protobuf channels follow the MCAP protobuf profile: schema encoding
// "protobuf", schema data a serialized google.protobuf.FileDescriptorSet
// (the .proto files are sim/recording/proto/), message encoding
// "protobuf", so Foxglove and Lichtblick decode every channel without a
// plugin. Older recordings (format demtrack-recording-v1: CLOCK_MONOTONIC
// log times, the v1 layouts below, JSON events and /tf) are still read:
// every decode_* takes the channel's message encoding.
// Attachments: "config/<name>", "profiles/<name>", "calibration/<name>".
// Metadata: "demtrack.recording" (format version, writer), "demtrack.clock",
// plus whatever the caller adds.
//
// Binary v1 layouts (all little-endian, f64 = IEEE-754 binary64; each
// starts with a version byte, 1). packet.v1 is still written; the others
// are read from older recordings only.
//   packet.v1:  u8 version, u8 transport, u8 kind, u8 can_flags, u8 endpoint,
//               u8[3] zero, i64 t_ns, u64 seq, u32 can_id, u32 n, u8[n] bytes
//               (device_id is the channel's metadata, not repeated)
//   imu_sample.v1: u8 version, u8 sensor, u16 present (bit 0 device_ns,
//               1 counter, 2 gyro, 3 accel, 4 free_accel, 5 mag,
//               6 orientation, 7 delta_q, 8 delta_v), u8 mag_unit, u8 frame,
//               u8 status bits (0 orientation_valid, 1 clip acc, 2 clip gyro,
//               3 clip mag), u8 zero, u32 status raw, i64 host_ns, then the
//               present fields in bit order: i64 device_ns, u32 counter,
//               vectors as 3 f64 (x, y, z), quaternions as 4 f64 (x, y, z, w)
//   glove_sample.v1: u8 version, u8 hand, u8 present (bit 0 device_ns,
//               1 counter), u8 zero, u32 sensor mask (bit i = GloveSensor i),
//               i64 host_ns, [i64 device_ns], [u32 counter], then per present
//               sensor in index order f64 raw, f64 normalized
//   frame.v1:   u8 version, u8[3] zero, u32 joint count, i64 t_ns, per joint:
//               u32 name length + UTF-8 name, u32 flags, 6 f64 DEM pose
//               (e1 rotation vector rad, e2 linear part m; see DEM.md),
//               6 f64 DEM velocity (angular rad/s, linear m/s)
//
// Failure policy: the first write error (a full disk, EIO) stops the
// recording, never the caller: every later record_* returns false at once
// and counts a drop; error() says what happened and where. Records with
// non-finite numbers or negative times are rejected and counted, never
// written.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "drivers/packet.hpp"
#include "fusion/samples.hpp"
#include "sim/mcap/mcap_reader.hpp"
#include "sim/mcap/mcap_writer.hpp"

namespace demtrack::mcap {

// ------------------------------------------------------------ encodings

std::vector<std::uint8_t> encode_packet(const Packet& p);
/// Decodes packet.v1; `device_id` comes from the channel. nullopt (with
/// `error` set) on a wrong version, bad enum value or length mismatch.
std::optional<Packet> decode_packet(std::span<const std::uint8_t> data, std::string device_id,
                                    std::string& error);
/// decode_packet without copying the payload: the header fields go into
/// `p` (its device_id and bytes untouched), `payload` views into `data`.
bool decode_packet_view(std::span<const std::uint8_t> data, Packet& p,
                        std::span<const std::uint8_t>& payload, std::string& error);

/// The message encoding of this version's decoded channels.
inline constexpr std::string_view kProtobufEncoding = "protobuf";

/// protobuf demtrack.msg.ImuSample.
std::vector<std::uint8_t> encode_imu_sample(const ImuSample& s);
/// Decodes a message of a /devices/<id>/imu channel of `message_encoding`
/// ("protobuf" or the older "demtrack.imu_sample.v1"); `device_id` comes
/// from the channel. nullopt with `error` set on damage or an unknown encoding.
std::optional<ImuSample> decode_imu_sample(std::string_view message_encoding,
                                           std::span<const std::uint8_t> data,
                                           std::string device_id, std::string& error);
std::vector<std::uint8_t> encode_imu_sample_v1(const ImuSample& s);
std::optional<ImuSample> decode_imu_sample_v1(std::span<const std::uint8_t> data,
                                              std::string device_id, std::string& error);

/// protobuf demtrack.msg.GloveSample.
std::vector<std::uint8_t> encode_glove_sample(const GloveSample& s);
/// As decode_imu_sample, for "protobuf" or "demtrack.glove_sample.v1".
std::optional<GloveSample> decode_glove_sample(std::string_view message_encoding,
                                               std::span<const std::uint8_t> data,
                                               std::string device_id, std::string& error);
std::vector<std::uint8_t> encode_glove_sample_v1(const GloveSample& s);
std::optional<GloveSample> decode_glove_sample_v1(std::span<const std::uint8_t> data,
                                                  std::string device_id, std::string& error);

/// One joint of an output (or ground-truth) frame.
struct JointState {
  std::string name;                  ///< joint name (OpenXR hand joint or arm chain name)
  std::array<double, 6> pose{};      ///< DEM pose: e1 (rotation vector, rad), e2 (linear part, m)
  std::array<double, 6> velocity{};  ///< DEM velocity: angular (rad/s), linear (m/s)
  std::uint32_t flags = 0;           ///< validity/tracking flags as the fuser defines them
  bool operator==(const JointState&) const = default;
};

/// A frame as recorded: every joint at one time.
struct FrameRecord {
  std::int64_t t_ns = 0;  ///< CLOCK_MONOTONIC ns the frame refers to
  std::vector<JointState> joints;
  bool operator==(const FrameRecord&) const = default;
};

/// protobuf demtrack.msg.Frame (the exact DEM values and flags, and for plots
/// the angle in degrees, the angular velocity in deg/s and the flags by name).
std::vector<std::uint8_t> encode_frame(const FrameRecord& f);
/// Decodes a /frames or /ground_truth message of `message_encoding`
/// ("protobuf" or the older "demtrack.frame.v1"), exactly as recorded.
std::optional<FrameRecord> decode_frame(std::string_view message_encoding,
                                        std::span<const std::uint8_t> data, std::string& error);
std::vector<std::uint8_t> encode_frame_v1(const FrameRecord& f);
std::optional<FrameRecord> decode_frame_v1(std::span<const std::uint8_t> data, std::string& error);

enum class EventKind : std::uint8_t { state = 0, error = 1 };
std::string_view to_string(EventKind k);

/// A daemon event (/events).
struct EventRecord {
  std::int64_t t_ns = 0;  ///< CLOCK_MONOTONIC ns
  EventKind kind = EventKind::state;
  std::string source;  ///< component or device id
  std::string message;
  bool operator==(const EventRecord&) const = default;
};
/// protobuf demtrack.msg.Event.
std::vector<std::uint8_t> encode_event(const EventRecord& e);
/// Decodes an /events message of `message_encoding` ("protobuf" or the
/// older "json").
std::optional<EventRecord> decode_event(std::string_view message_encoding,
                                        std::span<const std::uint8_t> data, std::string& error);
std::optional<EventRecord> decode_event_json(std::span<const std::uint8_t> data,
                                             std::string& error);

/// One parent -> child transform for foxglove.FrameTransforms: the child
/// frame's pose in the parent frame. `rotation` maps child-frame vectors
/// into the parent frame (v_parent = q * v_child * q^-1 + translation).
struct Transform {
  std::string parent;
  std::string child;
  Eigen::Vector3d translation_m = Eigen::Vector3d::Zero();
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
};

/// The protobuf foxglove.FrameTransforms message for `transforms`, each
/// stamped `wall_ns` (CLOCK_REALTIME ns, the log time's clock, which is
/// what Foxglove matches transforms by); nullopt if a number is not
/// finite or wall_ns < 0.
std::optional<std::vector<std::uint8_t>> encode_frame_transforms(
    std::int64_t wall_ns, std::span<const Transform> transforms);

/// One bone of the Agent, in the world frame (m).
struct Bone {
  std::string parent;                                ///< the parent joint the bone starts at
  std::string joint;                                 ///< the child joint the bone ends at
  Eigen::Vector3d from_m = Eigen::Vector3d::Zero();  ///< parent joint position
  Eigen::Vector3d to_m = Eigen::Vector3d::Zero();    ///< child joint position
};
/// The protobuf foxglove.SceneUpdate showing `bones`: one entity "agent"
/// in frame "world", one LINE_LIST with a point per joint and an index
/// pair per bone, stamped `wall_ns`; nullopt if a number is not finite or
/// wall_ns < 0.
std::optional<std::vector<std::uint8_t>> encode_bones_scene(std::int64_t wall_ns,
                                                            std::span<const Bone> bones);

/// The protobuf foxglove.PoseInFrame of `pose` (child frame `pose.child`
/// in frame `pose.parent`) stamped `wall_ns`; nullopt if a number is not
/// finite or wall_ns < 0.
std::optional<std::vector<std::uint8_t>> encode_pose_in_frame(std::int64_t wall_ns,
                                                              const Transform& pose);

/// The MCAP protobuf profile's schema data for one of our message types
/// ("demtrack.msg.Frame", "foxglove.FrameTransforms", ...): a serialized
/// google.protobuf.FileDescriptorSet holding its file and every file it
/// imports. Empty for an unknown name.
std::vector<std::uint8_t> protobuf_schema(std::string_view full_name);

/// The offset from a recording's message times (CLOCK_MONOTONIC) to its
/// log times (CLOCK_REALTIME): the two clocks read together at the start.
struct ClockMapping {
  std::int64_t monotonic_ns = 0;
  std::int64_t realtime_ns = 0;
  std::int64_t offset_ns() const { return realtime_ns - monotonic_ns; }
  /// Both clocks now.
  static ClockMapping now();
};
/// The clock mapping a recording stores ("demtrack.clock"); for a
/// recording without one (format v1: log times are CLOCK_MONOTONIC) a
/// zero offset. nullopt with `error` when the metadata is present but
/// unreadable.
std::optional<ClockMapping> read_clock(const Reader& reader, std::string& error);
/// Its name.
inline constexpr std::string_view kClockMetadata = "demtrack.clock";

// ------------------------------------------------------------ recorder

/// What the recording says about a device (its packet channel's metadata).
struct DeviceInfo {
  std::string device_id;
  Transport transport = Transport::hid;
  std::string codec;    ///< decoder name, e.g. "xbus", "5dt-ultra"
  std::string profile;  ///< device profile name, "" if none
};

/// The chunk groups a recording's channels are written in (Writer, "Chunk
/// groups"): what replay plays, the raw packets and /events, apart from
/// everything derived from them (samples, frames, ground truth, /tf, the
/// Agent's bones and root pose), so a replay decompresses only the first.
inline constexpr std::uint8_t kReplayedChunkGroup = 0;
inline constexpr std::uint8_t kDerivedChunkGroup = 1;

class Recorder {
 public:
  /// Starts a recording on `out` (see Writer for the options). Log times
  /// are message times + clock.offset_ns() (the wall clock of the session;
  /// a fixed mapping makes a generated file reproducible).
  Recorder(std::unique_ptr<Output> out, WriterOptions options,
           ClockMapping clock = ClockMapping::now());
  /// Never null; a file that cannot be opened gives a stopped recorder.
  static std::unique_ptr<Recorder> open_file(const std::string& path, WriterOptions options,
                                             ClockMapping clock = ClockMapping::now());
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  /// Declares a device: creates its packet channel. Idempotent per id.
  bool add_device(const DeviceInfo& device);

  /// Each record_* takes the caller's CLOCK_MONOTONIC `now_ns` for the
  /// chunk time bound. A packet of an undeclared device declares it with
  /// an empty codec.
  bool record_packet(const Packet& p, std::int64_t now_ns);
  bool record_imu(const ImuSample& s, std::int64_t now_ns);
  bool record_glove(const GloveSample& s, std::int64_t now_ns);
  bool record_frame(const FrameRecord& f, std::int64_t now_ns);
  bool record_ground_truth(const FrameRecord& f, std::int64_t now_ns);
  bool record_transforms(std::int64_t t_ns, std::span<const Transform> transforms,
                         std::int64_t now_ns);
  /// The Agent's bones at `t_ns` on /agent/bones.
  bool record_bones(std::int64_t t_ns, std::span<const Bone> bones, std::int64_t now_ns);
  /// The root joint's pose in the world at `t_ns` on /agent/root_pose.
  bool record_root_pose(std::int64_t t_ns, const Transform& pose, std::int64_t now_ns);
  bool record_event(std::int64_t t_ns, EventKind kind, std::string_view source,
                    std::string_view message, std::int64_t now_ns);

  /// Stores a configuration file, device profile or calibration file as
  /// an attachment named "config/<name>", "profiles/<name>",
  /// "calibration/<name>". `t_ns` is the log time.
  bool attach_configuration(std::string_view name, std::string_view media_type,
                            std::string_view content, std::int64_t t_ns);
  bool attach_profile(std::string_view name, std::string_view media_type, std::string_view content,
                      std::int64_t t_ns);
  bool attach_calibration(std::string_view name, std::string_view media_type,
                          std::string_view content, std::int64_t t_ns);
  bool add_metadata(std::string_view name, const StringMap& values);
  /// Any other attachment, under its full `name` (e.g. the pipeline's
  /// "descriptors/<slot>.bin", sim/recording/recorded_pipeline.hpp).
  bool attach_named(std::string_view name, std::string_view media_type, std::string_view content,
                    std::int64_t t_ns) {
    return attach("", name, media_type, content, t_ns);
  }

  /// Closes the open chunk if the time bound passed (call at least every
  /// max_chunk_age_ns / 2 when nothing is recorded).
  bool poll(std::int64_t now_ns);
  /// Finishes the file (summary, footer). Idempotent.
  bool close();

  /// False once a write failed (the recording stopped).
  bool recording() const { return writer_.ok() && !writer_.closed(); }
  const WriteError& error() const { return writer_.error(); }
  /// Records not written: after a stop, or rejected as invalid.
  std::uint64_t dropped() const { return dropped_; }
  std::uint64_t rejected() const { return rejected_; }
  const std::string& last_rejection() const { return last_rejection_; }
  const Writer& writer() const { return writer_; }
  const ClockMapping& clock() const { return clock_; }

 private:
  struct DeviceChannels {
    std::uint16_t packets = 0;
    std::uint16_t imu = 0;
    std::uint16_t glove = 0;
    std::uint32_t packet_seq = 0;
    std::uint32_t imu_seq = 0;
    std::uint32_t glove_seq = 0;
  };
  std::uint16_t protobuf_schema_id(std::uint16_t& id, std::string_view full_name);
  bool write(std::uint16_t channel, std::uint32_t& seq, std::int64_t t_ns,
             std::span<const std::uint8_t> data, std::int64_t now_ns);
  bool reject(std::string why);
  bool attach(std::string_view prefix, std::string_view name, std::string_view media_type,
              std::string_view content, std::int64_t t_ns);
  DeviceChannels* device(const std::string& id);

  Writer writer_;
  std::map<std::string, DeviceChannels> devices_;
  std::uint16_t packet_schema_ = 0;
  std::uint16_t imu_schema_ = 0;
  std::uint16_t glove_schema_ = 0;
  std::uint16_t frame_schema_ = 0;
  std::uint16_t event_schema_ = 0;
  std::uint16_t tf_schema_ = 0;
  std::uint16_t scene_schema_ = 0;
  std::uint16_t pose_schema_ = 0;
  std::uint16_t frames_ = 0, truth_ = 0, events_ = 0, tf_ = 0, bones_ = 0, root_ = 0;
  std::uint32_t frames_seq_ = 0, truth_seq_ = 0, events_seq_ = 0, tf_seq_ = 0, bones_seq_ = 0,
                root_seq_ = 0;
  ClockMapping clock_;
  std::uint64_t dropped_ = 0;
  std::uint64_t rejected_ = 0;
  std::string last_rejection_;
};

}  // namespace demtrack::mcap
