// What every simulated IMU device shares before its protocol encodes it:
// a model reading turned into the ImuSample the device would report, and
// the device's own orientation output (the truth seen through a small,
// seeded estimation error, as an AHRS's on-board filter delivers it).
//
// Frames: sensor frame as in imu_model.hpp; orientation maps the sensor
// frame to ENU. Units: rad/s, m/s², µT, ns.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>

#include "fusion/samples.hpp"
#include "sim/devices/imu_model.hpp"
#include "sim/motion/rng.hpp"

namespace demtrack::sim {

/// The device's own orientation estimate: q_reported = q_error · q_true
/// (both sensor → ENU), with q_error a constant heading error (about ENU
/// up, uniform in ±heading_error rad) composed with a white tilt/heading
/// noise of `noise` rad per axis (1σ).
class DeviceOrientation {
 public:
  explicit DeviceOrientation(std::uint64_t seed, double heading_error = 0.02, double noise = 0.002);
  Eigen::Quaterniond report(const Eigen::Quaterniond& true_sensor_to_enu);
  double heading_error() const { return heading_; }

 private:
  Rng rng_;
  double heading_;
  double noise_;
};

/// Where a device's counters and clock stand at power-up (after a
/// replug): reported counter = model counter − counter, reported device
/// time = model device time − device_t (the clock restarts at 0).
struct PowerUp {
  std::uint32_t counter = 0;
  double device_t = 0;  ///< s, on the model's device clock
};

/// The sample for one reading: counter and device_ns relative to
/// `power_up` (device_ns never negative), gyro, accel, mag (µT) as
/// measured, `orientation` when given, status raw = 0. device_id and
/// host_ns are left to the transport.
ImuSample reading_to_sample(const ImuReading& r, const PowerUp& power_up,
                            const Eigen::Quaterniond* orientation);

}  // namespace demtrack::sim
