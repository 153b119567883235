// A simulated trainee wearing simulated devices: a scripted motion
// (optionally preceded by the calibration plan's poses, performed at the
// plan's times), the sensor models of imu_model.hpp and glove_model.hpp,
// and the devices' real protocols (devices/ encoders), so what comes out
// are the same Packets a live transport would read — byte for byte what
// the hardware sends — plus the ground truth of every joint.
//
// Device kinds and their traffic:
//   glove_5dt_14 / glove_5dt_5  USB HID input reports of the 5DT Data
//                               Glove Ultra (PROTOCOLS.md), 75 Hz
//   xsens_usb                   Xbus MTData2 messages in USB bulk IN
//                               transfers (reassembled by the decoder), 100 Hz
//   xsens_can                   the MTi-680's CAN frames per sample group
//                               (devices/dbc/xsens_mti680.dbc), 100 Hz
//   hid_sensor                  HID Sensor usage-page input reports
//                               (accelerometer, gyrometer, magnetometer),
//                               report_descriptor() gives the descriptor, 100 Hz
//
// Time: motion time 0 is host time start_ns. advance(t) returns every
// packet with t_ns ≤ t not yet returned, in t_ns order (ties: device
// order, then the device's own order). Packet t_ns is the host receive
// time (the sample time plus a small, seeded transport latency); device
// clocks (counters, sample time fine) run with the model's offset and
// drift. After the motion ends, new sessions follow (seeds seed+1, …)
// so a daemon can run indefinitely (with a clip: the clip again).
//
// Determinism: the same TraineeConfig (seed included) and the same
// sequence of advance() and fault calls give bit-identical packets.
#pragma once

#include <array>
#include <bitset>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "devices/profiles/device_profile.hpp"
#include "drivers/packet.hpp"
#include "fusion/calibration_procedure.hpp"
#include "fusion/skeleton.hpp"
#include "sim/devices/glove_model.hpp"
#include "sim/devices/imu_model.hpp"
#include "sim/motion/ground_truth.hpp"
#include "sim/motion/motion.hpp"

namespace demtrack::sim {

enum class SimDeviceKind : std::uint8_t {
  glove_5dt_14 = 0,
  glove_5dt_5,
  xsens_usb,
  xsens_can,
  hid_sensor
};
std::string_view to_string(SimDeviceKind k);
std::optional<SimDeviceKind> sim_device_kind_from_string(std::string_view name);

struct SimDeviceSpec {
  std::string slot;  ///< the pipeline slot it is meant for
  SimDeviceKind kind = SimDeviceKind::xsens_usb;
  /// Stable id in the drivers' format, e.g. "hid:5d70:0001:sn=SIM-R:if0",
  /// "usb:2639:0003:sn=SIM00003", "can:if=vcan-sim". Empty: derived from
  /// the kind, slot and index.
  std::string device_id;
  std::string profile;  ///< devices/profiles name that decodes it ("5dt-ultra-14-right")
  /// IMUs: the body segment, as profiles name them ("right_forearm").
  std::string segment;
  Hand hand = Hand::right;  ///< gloves
  /// Mounting error: the sensor sits rotated by up to this angle (rad,
  /// random axis from the seed) from the profile's nominal axes.
  double mount_error = 0.2;
  std::optional<double> rate_hz;  ///< default per kind (see above)
  std::uint8_t can_base_id = 0;   ///< xsens_can: the MTi's CAN id base
};

struct TraineeConfig {
  std::uint64_t seed = 1;
  skel::BodyMeasurements body;
  std::int64_t start_ns = 0;  ///< host time of motion time 0
  /// Perform this plan first (at its times from start_ns); none: start
  /// with the session directly.
  std::optional<fusion::CalibrationPlan> calibration;
  double session_s = 60;  ///< length of each generated session
  /// A clip performed instead of the scripted sessions (e.g. a BVH
  /// import, sim/bvh): after the calibration plan the trainee stands
  /// relaxed for clip_blend_s (so no fade reaches into the plan's last
  /// averaging window) while easing into the clip's first pose
  /// (ClipPlayback, cross-faded over that hold), performs it whole, holds
  /// its last pose for clip_blend_s and performs it again (fading in over
  /// that hold, moved on the floor to where the last one ended) for as
  /// long as it runs. The hands of the
  /// sides where clip_drives_fingers is false ([left, right]) follow the
  /// scripted sessions (the glove's own motion).
  std::shared_ptr<const Motion> clip;
  std::array<bool, 2> clip_drives_fingers{};
  double clip_blend_s = 1.0;  ///< s
  ImuErrors imu_errors;
  GloveErrors glove_errors;
  std::vector<SimDeviceSpec> devices;
  /// Folders searched for SimDeviceSpec::profile (as "<name>.toml") before
  /// the built-in profiles ($DEMTRACK_PROFILE_DIR when set, else the
  /// source tree's devices/profiles) — the daemon's rule. The simulated
  /// hardware follows its profile: glove PID (model), Xbus output
  /// configuration, MTi CAN group and DBC, nominal IMU axes and segment.
  std::vector<std::string> profile_dirs;
  /// Two 14-sensor gloves and six Xsens USB IMUs (upper arm, forearm, hand
  /// per side). with_torso adds a seventh Xsens USB IMU on the chest (slot
  /// and segment "chest", last in the list, so the other devices keep their
  /// ids and mountings) — the daemon's default simulated station
  /// (daemon/station/sim_source.cpp): without it the fuser holds the torso
  /// fixed and the trainee's spine motion shows up in the shoulder joints.
  static TraineeConfig standard_station(std::uint64_t seed = 1, bool with_torso = false);
};

class SimulatedTrainee {
 public:
  /// Throws std::invalid_argument naming the device for an unknown
  /// segment, a profile whose codec does not fit the kind, etc.
  explicit SimulatedTrainee(TraineeConfig config);
  ~SimulatedTrainee();

  const TraineeConfig& config() const;
  /// The device specs with every default filled in (ids, profiles, rates).
  const std::vector<SimDeviceSpec>& devices() const;
  /// HID Sensor devices: their report descriptor; others: empty.
  const std::vector<std::uint8_t>& report_descriptor(std::size_t device) const;
  /// The profile a device follows (SimDeviceSpec::profile as loaded).
  const DeviceProfile& profile(std::size_t device) const;
  /// IMU devices: where the sensor really sits (the profile's nominal axes
  /// times the seeded mounting error), for scoring calibrations; nullopt
  /// for gloves.
  std::optional<ImuMount> imu_mount(std::size_t device) const;

  /// Appends every packet with t_ns ≤ t_ns not yet produced (see above).
  void advance(std::int64_t t_ns, std::vector<Packet>& out);

  /// The true state of every joint at host time t_ns. Exact for any t_ns
  /// from 30 s before the newest advance() on: older motion is dropped so
  /// an endless run stays bounded (see motion()).
  TruthFrame truth(std::int64_t t_ns) const;
  const skel::Skeleton& skeleton() const;
  /// The motion being performed (calibration prelude + sessions so far),
  /// a Session whose pieces ended over 30 s before the newest advance()
  /// are dropped (Session::drop_before).
  const Motion& motion() const;

  // Fault injection, effective from the next advance():
  /// Unplugged: no packets until replugged; a replugged device restarts
  /// its counters and sequence numbers, like a real re-enumeration.
  void set_plugged(std::size_t device, bool plugged);
  /// Stalled: plugged but silent.
  void set_stalled(std::size_t device, bool stalled);
  /// Garbage: this fraction of the device's packets get corrupted bytes
  /// (seeded: truncated, bit flips, wrong checksums).
  void set_garbage(std::size_t device, double fraction);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace demtrack::sim
