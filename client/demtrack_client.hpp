// demtrack DEM stream: the wire format and a receiver.
//
// One header, one source (demtrack_client.cpp), C++17 standard library and
// POSIX sockets only: copy both files into a simulator, or link the
// demtrack_client library. client/README.md describes the format for
// implementers in other languages; this header is the normative text.
//
// ---- Wire format, version 1 (all fields little-endian) ----
//
// A frame is the state of every joint at one time. It travels as one or
// more datagrams ("parts"); over UDP each part is < 1400 bytes, over a
// Unix datagram socket a frame is one part. Every part is
//
//   offset size  field
//   0      4     magic: the bytes 'D' 'E' 'M' 'S'
//   4      2     version (1)
//   6      2     header_size (48; a v1 reader rejects any other value)
//   8      2     record_size (208)
//   10     2     joint_count: records in the whole frame
//   12     1     part_index (0 … part_count − 1)
//   13     1     part_count (≥ 1)
//   14     2     records in this part
//   16     8     stream_seq: +1 per frame sent by this sender (gaps = lost)
//   24     8     frame_seq: the fuser's frame number (gaps = decimation)
//   32     8     t_ns: the time the frame refers to, CLOCK_MONOTONIC ns
//                (int64) of the sender's host
//   40     2     first_record: index within the frame of this part's first record
//   42     6     reserved, zero
//   48     …     records × record_size bytes
//
// A datagram's length is exactly header_size + records × record_size.
// A joint record (208 bytes):
//
//   0      2     joint index (the skeleton's flat order, kJointNames)
//   2      2     flags: bit 0 orientation valid, 1 orientation tracked,
//                2 angular velocity valid, 3 linear velocity valid,
//                4 joint limit active; bits 8–11 source (PoseSource)
//   4      4     reserved, zero
//   8      48    pose: DEM of the local pose (joint → parent frame):
//                e₁ rotation vector (rad) x y z, e₂ (m) x y z; f64
//   56     48    twist: angular velocity of the joint relative to its
//                parent (rad/s) x y z, linear part ṫ − ω × t (m/s) x y z,
//                parent frame; f64
//   104    48    rates: DEM parameter rates ė₁ (rad/s), ė₂ (m/s); f64
//   152    32    world rotation, unit quaternion x y z w (joint → world
//                frame: +x right, +y forward, +z up, origin on the floor
//                below the hips); f64
//   184    24    world position of the joint origin (m) x y z; f64. The
//                hips (not position-tracked) stay at (0, 0, h), h the
//                configured body's standing hips height; their pose is
//                the same pose, their parent being the world
//
// All floating-point values are finite; a receiver drops a part that
// carries a NaN or infinity.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace demtrack::client {

inline constexpr std::uint8_t kMagic[4] = {'D', 'E', 'M', 'S'};
inline constexpr std::uint16_t kVersion = 1;
inline constexpr std::size_t kHeaderSize = 48;
inline constexpr std::size_t kRecordSize = 208;
/// Over UDP every part is strictly smaller than this (bytes).
inline constexpr std::size_t kMaxUdpDatagram = 1400;
/// Joints of the demtrack skeleton (9 body joints + 2 × 26 OpenXR hand joints).
inline constexpr std::size_t kJointCount = 61;
/// Snake-case names in joint index order ("hips", …, "left_palm", …).
extern const std::array<const char*, kJointCount> kJointNames;

enum JointFlag : std::uint16_t {
  kOrientationValid = 1u << 0,
  kOrientationTracked = 1u << 1,
  kAngularVelocityValid = 1u << 2,
  kLinearVelocityValid = 1u << 3,
  kLimitActive = 1u << 4,
};
/// Source values (bits 8–11 of the flags).
enum class Source : std::uint8_t {
  exact = 0,
  interpolated,
  predicted,
  held,
  decaying,
  invalid,
  fixed
};

struct JointRecord {
  std::uint16_t index = 0;
  std::uint16_t flags = 0;                           ///< JointFlag bits | source << 8
  std::array<double, 6> pose{};                      ///< e₁ (rad), e₂ (m)
  std::array<double, 6> twist{};                     ///< ω (rad/s), v (m/s), parent frame
  std::array<double, 6> rates{};                     ///< ė₁ (rad/s), ė₂ (m/s)
  std::array<double, 4> world_rotation{0, 0, 0, 1};  ///< x y z w, joint → world
  std::array<double, 3> world_position{};            ///< m, world frame

  Source source() const { return static_cast<Source>((flags >> 8) & 0xF); }
};

struct Frame {
  std::uint64_t stream_seq = 0;
  std::uint64_t frame_seq = 0;
  std::int64_t t_ns = 0;
  std::vector<JointRecord> joints;
};

/// Encodes `frame` as parts, each at most `max_datagram − 1` bytes
/// (0 = one part, for Unix datagram sockets). `bytes` receives the parts
/// back to back, `ends` each part's end offset. Precondition: at most
/// 65535 joints and 255 parts.
void encode(const Frame& frame, std::size_t max_datagram, std::vector<std::uint8_t>& bytes,
            std::vector<std::size_t>& ends);

struct Stats {
  std::uint64_t datagrams = 0;    ///< received, valid or not
  std::uint64_t frames = 0;       ///< complete frames handed out
  std::uint64_t bad_magic = 0;    ///< not a DEM stream datagram
  std::uint64_t bad_version = 0;  ///< a version (or header/record size) this reader does not know
  std::uint64_t bad_length = 0;   ///< truncated, padded, or fields that contradict each other
  std::uint64_t bad_values = 0;   ///< NaN or infinity in a record
  std::uint64_t lost_frames = 0;  ///< stream_seq values skipped between delivered frames
  std::uint64_t incomplete_frames = 0;  ///< frames of which some but not all parts arrived
  std::uint64_t stale = 0;              ///< duplicate parts and parts of frames already passed
  std::uint64_t restarts = 0;           ///< the sender started over (stream_seq went back)
  std::string last_error;               ///< the newest rejection's reason
};

/// Reassembles parts into frames; no I/O, so it runs on any byte source
/// (and under a fuzzer). Keeps one frame in progress: a part of a newer
/// frame abandons it (counted incomplete).
class Reassembler {
 public:
  /// Feeds one datagram. True when it completed a frame (then frame()).
  bool feed(const std::uint8_t* data, std::size_t size);
  const Frame& frame() const { return done_; }
  const Stats& stats() const { return stats_; }

 private:
  bool reject(std::uint64_t Stats::*counter, const std::string& why);
  Stats stats_;
  Frame partial_;
  Frame done_;
  std::vector<bool> have_;
  std::size_t parts_seen_ = 0;
  std::size_t part_count_ = 0;
  bool in_progress_ = false;
  bool delivered_any_ = false;
  std::uint64_t last_delivered_ = 0;
};

/// A bound datagram socket plus a Reassembler.
class Receiver {
 public:
  /// Binds UDP `address`:`port` (numeric; port 0 = any free port, see
  /// port()). Null and `error` on failure.
  static std::unique_ptr<Receiver> udp(const std::string& address, std::uint16_t port,
                                       std::string& error);
  /// Binds a Unix datagram socket at `path` (an old socket file there is
  /// replaced; the file is removed again on destruction).
  static std::unique_ptr<Receiver> unix_path(const std::string& path, std::string& error);
  ~Receiver();
  Receiver(const Receiver&) = delete;
  Receiver& operator=(const Receiver&) = delete;

  /// Waits up to `timeout_ms` (−1: forever) for the next complete frame.
  bool next(Frame& out, int timeout_ms);
  const Stats& stats() const { return reassembler_.stats(); }
  std::uint16_t port() const { return port_; }

 private:
  Receiver() = default;
  int fd_ = -1;
  std::uint16_t port_ = 0;
  std::string unix_path_;
  Reassembler reassembler_;
  std::vector<std::uint8_t> buffer_;
};

}  // namespace demtrack::client
