// One IMU's path through the fuser: samples → (clock sync) → orientation
// filter → a short history of timed orientations and rates that the output
// tick samples at any time, saying whether the value was exact,
// interpolated or predicted.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <deque>
#include <functional>
#include <optional>

#include "fusion/clock_sync.hpp"
#include "fusion/frame.hpp"
#include "fusion/orientation_filter.hpp"
#include "fusion/orientation_mag_calibration.hpp"
#include "fusion/samples.hpp"

namespace demtrack::fusion {

/// What a track knows at one instant, on the host timeline.
struct ImuState {
  std::int64_t t_ns = 0;
  Eigen::Quaterniond orientation;  ///< sensor → earth frame of the track (ENU in 9D)
  Eigen::Vector3d omega;           ///< bias-corrected angular rate, sensor frame, rad/s
};

struct ImuQuery {
  ImuState state;
  PoseSource source = PoseSource::invalid;
  std::int64_t age_ns = 0;  ///< frame time − newest sample time (≥ 0 when predicting)
};

struct ImuTrackOptions {
  double sample_period_s = 0.01;        ///< nominal, for the filter's design
  bool use_magnetometer = true;         ///< 9D; else 6D
  bool use_device_orientation = false;  ///< take the device's own quaternion (Xsens, HID Sensor)
  std::int64_t max_prediction_ns = 50'000'000;  ///< predict at most this far past the newest sample
  std::size_t history = 64;                     ///< samples kept for interpolation
};

class ImuTrack {
 public:
  explicit ImuTrack(ImuTrackOptions options = {});

  /// What the body's motion explains of an accelerometer sample
  /// (SegmentAcceleration): given the sample's time on the host timeline
  /// (clock sync applied, ns) and its bias-corrected rate (rad/s, sensor
  /// frame), the acceleration of the sensor's point (m/s², sensor frame),
  /// which is subtracted from the accelerometer before the orientation
  /// filter.
  using ExplainAccel =
      std::function<Eigen::Vector3d(std::int64_t t_ns, const Eigen::Vector3d& rate)>;

  /// Feeds a decoded sample. Samples without gyro and accel (and without a
  /// device orientation when that is used) are counted and ignored.
  /// `explain` (may be empty) is asked once per sample the filter takes.
  void push(const ImuSample& s, const ExplainAccel& explain = {});

  /// The state at host time t_ns: exact/interpolated inside the history,
  /// predicted up to max_prediction_ns past it (rotating on at the newest
  /// rate), nullopt beyond that or before any sample.
  std::optional<ImuQuery> at(std::int64_t t_ns) const;

  /// Magnetometer hard-iron calibration: from start_mag_calibration() on,
  /// every raw reading (in the sample's unit) is collected; then
  /// finish_mag_calibration() fits the sphere (or ellipsoid), and on
  /// success corrects every later reading (W (m − b)) and restarts the filter's first-
  /// heading averaging. nullopt and `error` when the fit is not trusted
  /// (the readings stay as they were).
  void start_mag_calibration();
  std::optional<MagSphere> finish_mag_calibration(const MagSphereOptions& o, std::string* error);
  /// The hard-iron offset subtracted from the readings (zero until
  /// calibrated) and the soft-iron correction applied after it.
  const Eigen::Vector3d& mag_offset() const { return mag_offset_; }
  const Eigen::Matrix3d& mag_correction() const { return mag_correction_; }

  std::optional<std::int64_t> newest_ns() const;
  const OrientationFilter& filter() const { return filter_; }
  std::uint64_t ignored() const { return ignored_; }

 private:
  ImuTrackOptions options_;
  OrientationFilter filter_;
  ClockSync clock_;
  std::deque<ImuState> history_;
  std::uint64_t ignored_ = 0;
  Eigen::Vector3d mag_offset_ = Eigen::Vector3d::Zero();
  Eigen::Matrix3d mag_correction_ = Eigen::Matrix3d::Identity();
  std::optional<MagSphereFit> mag_fit_;  // collecting while set
  /// The device's earth frame → ENU, for device orientations in NED/NWU.
  static Eigen::Quaterniond to_enu(EarthFrame f);
};

}  // namespace demtrack::fusion
