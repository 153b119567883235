// A MEMS IMU strapped to a body segment: true kinematics from the motion,
// then the errors real sensors have — white noise, turn-on bias and bias
// random walk, scale-factor and axis-misalignment errors, hard- and
// soft-iron magnetometer distortion, transient magnetic disturbances,
// sample-time jitter and dropped samples. Deterministic for a seed.
//
// Frames: world = ENU; sensor = the IMU's own axes. Units: s, rad/s,
// m/s² (specific force: gravity included, reads +9.81 on the up axis at
// rest), µT.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <vector>

#include "fusion/skeleton.hpp"
#include "sim/motion/motion.hpp"
#include "sim/motion/rng.hpp"

namespace demtrack::sim {

inline constexpr double kGravity = 9.80665;  ///< m/s²

/// Where the IMU sits: on `segment`, at `offset` (m, segment frame),
/// rotated by `sensor_to_segment` (maps sensor-frame vectors to the
/// segment frame).
struct ImuMount {
  skel::JointIndex segment = 0;
  Eigen::Quaterniond sensor_to_segment = Eigen::Quaterniond::Identity();
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
};

/// Error magnitudes (1σ unless said otherwise). Defaults describe a
/// consumer-grade MEMS IMU of the kind trackers use.
struct ImuErrors {
  double rate_hz = 100;                 ///< nominal sample rate
  double gyro_noise_density = 1.2e-4;   ///< rad/s/√Hz (≈ 0.007 °/s/√Hz)
  double gyro_bias = 8.7e-3;            ///< rad/s turn-on bias (≈ 0.5 °/s)
  double gyro_bias_walk = 2e-5;         ///< rad/s/√s
  double gyro_scale = 0.003;            ///< scale-factor error, fraction
  double gyro_misalignment = 0.002;     ///< rad, per off-diagonal term
  double accel_noise_density = 1.5e-3;  ///< m/s²/√Hz (≈ 150 µg/√Hz)
  double accel_bias = 0.03;             ///< m/s²
  double accel_bias_walk = 1e-4;        ///< m/s²/√s
  double accel_scale = 0.003;
  double accel_misalignment = 0.002;
  double mag_noise = 0.25;                        ///< µT per sample
  double hard_iron = 1.5;                         ///< µT per axis
  double soft_iron = 0.02;                        ///< per matrix element
  Eigen::Vector3d earth_field{0.0, 19.5, -44.0};  ///< µT in ENU (central Europe)
  double disturbance_rate = 0.05;                 ///< transient magnetic disturbances per second
  double disturbance_field = 25;                  ///< µT peak of a disturbance
  double jitter = 50e-6;                          ///< s, sample-time jitter
  double dropout = 0.002;                         ///< probability a sample is lost in transport
  double clock_drift_ppm = 30;                    ///< device clock rate error, ppm (1σ)
};

/// One delivered measurement.
struct ImuReading {
  std::uint32_t counter = 0;  ///< device sample counter (counts dropped samples too)
  double t = 0;               ///< true time of the measurement, s (motion time)
  double device_t = 0;        ///< the device's own clock, s (offset and drift)
  Eigen::Vector3d gyro;       ///< rad/s, sensor frame
  Eigen::Vector3d accel;      ///< m/s², sensor frame
  Eigen::Vector3d mag;        ///< µT, sensor frame
  /// Orientation increment since the previous sample (sensor frame then →
  /// sensor frame now), as a strapdown-integrating IMU computes it from its
  /// internal high-rate gyro: the true rotation with the gyro's scale,
  /// misalignment, bias and integrated white noise, and no coning error.
  Eigen::Quaterniond delta_q = Eigen::Quaterniond::Identity();
  Eigen::Quaterniond true_orientation;  ///< sensor → world, the truth at t
};

/// True, error-free sensor kinematics at time t.
struct ImuTruth {
  Eigen::Quaterniond orientation;  ///< sensor → world
  Eigen::Vector3d gyro;            ///< rad/s, sensor frame
  Eigen::Vector3d specific_force;  ///< m/s², sensor frame
  Eigen::Vector3d field;           ///< earth field, µT, sensor frame (no disturbance)
};
ImuTruth imu_truth(const Motion& m, const skel::Skeleton& s, const ImuMount& mount,
                   const Eigen::Vector3d& earth_field, double t);

class ImuModel {
 public:
  ImuModel(ImuMount mount, ImuErrors errors, std::uint64_t seed);

  /// Every reading the device delivers with a nominal sample time before
  /// t1 (s), continuing the sample sequence from the previous call.
  std::vector<ImuReading> advance(const Motion& m, const skel::Skeleton& s, double t1);

  const ImuMount& mount() const { return mount_; }
  const ImuErrors& errors() const { return errors_; }
  /// The current gyro bias (rad/s, sensor frame), for scoring estimators.
  const Eigen::Vector3d& gyro_bias() const { return gyro_bias_; }
  /// The magnetometer's hard-iron offset (µT, sensor frame) and soft-iron
  /// matrix, for scoring magnetometer calibrations.
  const Eigen::Vector3d& hard_iron() const { return hard_iron_; }
  const Eigen::Matrix3d& soft_iron() const { return soft_iron_; }

 private:
  Eigen::Vector3d disturbance(double t) const;

  ImuMount mount_;
  ImuErrors errors_;
  Rng rng_;
  // The increments' noise has its own stream, so that adding them left
  // every other reading of a seed as it was.
  Rng increment_rng_;
  Eigen::Matrix3d gyro_gain_, accel_gain_, soft_iron_;
  Eigen::Vector3d gyro_bias_, accel_bias_, hard_iron_;
  struct Disturbance {
    double start, duration;
    Eigen::Vector3d field;  // µT, world
  };
  std::vector<Disturbance> disturbances_;
  double clock_scale_ = 1;
  double clock_offset_ = 0;
  std::uint32_t counter_ = 0;
  double last_t_ = 0;
  // The true sensor orientation at the previous sample (delivered or not),
  // where the next increment starts.
  std::optional<Eigen::Quaterniond> previous_orientation_;
};

}  // namespace demtrack::sim
