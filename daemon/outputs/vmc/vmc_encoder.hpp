// One frame → the VMC messages as OSC bundles, each bundle one UDP
// datagram below the size limit (VMC receivers read one datagram per
// bundle; 1400 bytes stays under a 1500-byte Ethernet MTU with IP/UDP
// headers and VPN overhead, so nothing is IP-fragmented).
//
// Per frame, in this order (protocol.vmc.info, Performer → Marionette):
//   /VMC/Ext/Root/Pos  "root", position 0, rotation identity: the world
//                      origin; the Hips bone carries the body's world pose.
//   /VMC/Ext/Bone/Pos  per bone: Unity name, localPosition (x y z, m),
//                      localRotation (x y z w), Unity frame (vmc_coordinates.hpp).
//   /VMC/Ext/OK        loaded (1), calibration state, calibration mode (0,
//                      normal), tracking status (1 ok / 0 lost).
//   /VMC/Ext/T         time, s (float) since the sink's first frame: float32
//                      seconds of CLOCK_MONOTONIC since boot would lose
//                      milliseconds after a few days of uptime.
// Bundles carry the time tag "immediately": our clock is CLOCK_MONOTONIC,
// not NTP, and receivers apply VMC data on arrival anyway.
//
// Invalid joints. VMC has no "invalid" bone, and a receiver keeps a bone
// it is not sent at its last value, which would freeze a hand mid-grip
// when a glove drops out. So every bone is sent every frame, and a joint
// whose orientation is not valid (or not finite) is sent in the fuser's
// neutral pose (fusion::neutral_pose: the N-pose with open hands, what
// every other output shows for it) and counted.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "daemon/outputs/output_options.hpp"
#include "daemon/outputs/vmc/vmc_bones.hpp"
#include "fusion/frame.hpp"
#include "fusion/skeleton.hpp"

namespace demtrack::daemon::vmc {

/// VMC calibration states (/VMC/Ext/OK, second argument).
enum class CalibrationState : std::int32_t {
  uncalibrated = 0,
  waiting_for_calibration = 1,
  calibrating = 2,
  calibrated = 3,
};

/// Datagrams must be strictly smaller than this (bytes).
inline constexpr std::size_t kMaxDatagram = 1400;

class Encoder {
 public:
  Encoder(VmcOptions::Mode mode, const skel::Skeleton& skeleton);

  /// Encodes `frame`; `time_s` goes to /VMC/Ext/T. Replaces the previous
  /// frame's datagrams.
  void encode(const fusion::Frame& frame, double time_s, CalibrationState calibration);

  std::size_t datagram_count() const { return ends_.size(); }
  std::span<const std::uint8_t> datagram(std::size_t i) const;

  /// Bones of the last frame sent at the T-pose because a joint on their
  /// chain had no valid (finite) rotation.
  std::size_t neutral_bones() const { return neutral_bones_; }
  /// /VMC/Ext/OK's tracking status of the last frame: 1 when every sent
  /// bone's joints had valid rotations.
  bool tracking() const { return neutral_bones_ == 0; }

  std::span<const BoneMapping> bones() const { return bones_; }

 private:
  std::span<const BoneMapping> bones_;
  const skel::Skeleton& skeleton_;
  std::array<Eigen::Quaterniond, skel::kJointCount> neutral_;  ///< fusion::neutral_pose
  std::vector<std::uint8_t> bytes_;
  std::vector<std::size_t> ends_;  // end offset of each datagram in bytes_
  std::size_t neutral_bones_ = 0;
};

}  // namespace demtrack::daemon::vmc
