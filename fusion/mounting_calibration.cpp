#include "fusion/mounting_calibration.hpp"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <numbers>

#include "fusion/elbow_axis_calibration.hpp"

namespace demtrack::fusion {
namespace {

using Eigen::Matrix3d;
using Eigen::Quaterniond;
using Eigen::Vector3d;

double angle_between(const Vector3d& a, const Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

double heading_of(const Quaterniond& q) { return 2.0 * std::atan2(q.z(), q.w()); }

}  // namespace

std::optional<MountingFit> fit_mounting(const std::vector<DirectionPair>& pairs,
                                        double min_spread_rad, std::string* error) {
  const auto fail = [&](const char* why) -> std::optional<MountingFit> {
    if (error) *error = why;
    return std::nullopt;
  };
  if (pairs.size() < 2) return fail("fewer than two directions");
  std::vector<DirectionPair> unit;
  unit.reserve(pairs.size());
  for (const DirectionPair& p : pairs) {
    const double ns = p.in_sensor.norm(), ng = p.in_segment.norm();
    if (!p.in_sensor.allFinite() || !p.in_segment.allFinite() || !(ns > 0) || !(ng > 0))
      return fail("a non-finite or zero direction");
    unit.push_back({p.in_sensor / ns, p.in_segment / ng});
  }
  MountingFit fit;
  for (std::size_t i = 0; i < unit.size(); ++i)
    for (std::size_t j = i + 1; j < unit.size(); ++j)
      fit.spread =
          std::max(fit.spread,
                   std::acos(std::min(1.0, std::abs(unit[i].in_segment.dot(unit[j].in_segment)))));
  if (!(fit.spread >= min_spread_rad)) return fail("the directions are (nearly) parallel");

  // Wahba's problem: R = argmax tr(Rᵀ B), B = Σ s gᵀ; with B = U S Vᵀ the
  // proper rotation is U diag(1, 1, det U det V) Vᵀ.
  Matrix3d b = Matrix3d::Zero();
  for (const DirectionPair& p : unit) b += p.in_sensor * p.in_segment.transpose();
  const Eigen::JacobiSVD<Matrix3d> svd(b, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Matrix3d d = Matrix3d::Identity();
  d(2, 2) = svd.matrixU().determinant() * svd.matrixV().determinant() < 0 ? -1.0 : 1.0;
  const Matrix3d r = svd.matrixU() * d * svd.matrixV().transpose();
  fit.segment_to_sensor = Quaterniond(r).normalized();
  for (const DirectionPair& p : unit)
    fit.residual = std::max(fit.residual, angle_between(r * p.in_segment, p.in_sensor));
  return fit;
}

namespace {

// The 9D IMUs' headings against their median; see
// MultiPoseOptions::max_heading_deviation_rad.
void replace_heading_outliers(const FuserConfig& config, double max_deviation, BodyCalibration& cal,
                              std::vector<MultiPoseImuResult>& out) {
  // Only the IMUs refined here: the others carry the single pose's shared
  // heading, a mean that the outlier itself has pulled.
  std::vector<std::size_t> earth;
  for (std::size_t i = 0; i < config.imus.size() && i < cal.imus.size() && i < out.size(); ++i) {
    const ImuBinding& b = config.imus[i];
    if (out[i].refined && (b.track.use_magnetometer || b.track.use_device_orientation))
      earth.push_back(i);
  }
  if (!(max_deviation > 0) || earth.size() < 3) return;
  // Median of the offsets from the circular mean: angles near ±π stay whole.
  double s = 0, c = 0;
  for (const std::size_t i : earth) {
    s += std::sin(cal.imus[i].heading);
    c += std::cos(cal.imus[i].heading);
  }
  const double mean = std::atan2(s, c);
  std::vector<double> offsets;
  offsets.reserve(earth.size());
  for (const std::size_t i : earth)
    offsets.push_back(std::remainder(cal.imus[i].heading - mean, 2 * std::numbers::pi));
  std::sort(offsets.begin(), offsets.end());
  const std::size_t mid = offsets.size() / 2;
  const double median_offset =
      offsets.size() % 2 == 1 ? offsets[mid] : 0.5 * (offsets[mid - 1] + offsets[mid]);
  const double median = std::remainder(mean + median_offset, 2 * std::numbers::pi);
  for (const std::size_t i : earth) {
    const double d = std::remainder(cal.imus[i].heading - median, 2 * std::numbers::pi);
    if (std::abs(d) <= max_deviation) continue;
    cal.imus[i].heading = median;
    out[i].heading = median;
    out[i].heading_outlier = d;
  }
}

}  // namespace

StaticPoseCapture capture_static_pose(const Fuser& fuser, const anat::PostureAngles& posture,
                                      std::int64_t t_ns) {
  StaticPoseCapture c;
  c.posture = posture;
  c.t_ns = t_ns;
  const std::size_t n = fuser.config().imus.size();
  c.sensor_to_earth.resize(n);
  c.heading_offset.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const ImuTrack& track = fuser.imu_track(i);
    const auto q = track.at(t_ns);
    if (!q) continue;
    c.sensor_to_earth[i] = q->state.orientation;
    const ImuTrackOptions& o = fuser.config().imus[i].track;
    if (o.use_magnetometer && !o.use_device_orientation)
      c.heading_offset[i] = track.filter().heading_offset();
  }
  return c;
}

std::vector<MultiPoseImuResult> refine_mounting(Fuser& fuser,
                                                const std::vector<StaticPoseCapture>& poses,
                                                const MultiPoseOptions& options) {
  const std::size_t n = fuser.config().imus.size();
  std::vector<MultiPoseImuResult> out(n);
  if (poses.size() < 2) {
    for (auto& r : out) r.why_not = "fewer than two static poses";
    return out;
  }
  std::vector<std::array<Quaterniond, skel::kJointCount>> expected;
  expected.reserve(poses.size());
  for (const StaticPoseCapture& p : poses)
    expected.push_back(posture_orientations(fuser.skeleton(), p.posture));

  BodyCalibration cal = fuser.body_calibration();
  const Vector3d up = Vector3d::UnitZ();
  for (std::size_t i = 0; i < n; ++i) {
    MultiPoseImuResult& r = out[i];
    const skel::JointIndex seg = fuser.config().imus[i].segment;
    std::vector<DirectionPair> pairs;
    for (std::size_t k = 0; k < poses.size(); ++k) {
      if (poses[k].sensor_to_earth.size() != n || !poses[k].sensor_to_earth[i]) break;
      // Up in the sensor frame (the track's earth frame has +z up in 6D
      // and 9D alike) and, by the posture, in the segment frame.
      pairs.push_back(
          {poses[k].sensor_to_earth[i]->conjugate() * up, expected[k][seg].conjugate() * up});
    }
    if (pairs.size() != poses.size()) {
      r.why_not = "no data in every pose";
      continue;
    }
    std::string error;
    const auto fit = fit_mounting(pairs, options.min_spread_rad, &error);
    if (!fit) {
      r.why_not = error;
      continue;
    }
    r.fit = *fit;
    if (!(fit->residual <= options.max_residual_rad)) {
      r.why_not = "the poses disagree (residual above the limit)";
      continue;
    }
    // yaw(h) maps W to the track's earth frame: q_ES = yaw(h) q_WG R⁻¹.
    double s = 0, c = 0;
    for (std::size_t k = 0; k < poses.size(); ++k) {
      const double h = heading_of(*poses[k].sensor_to_earth[i] * fit->segment_to_sensor *
                                  expected[k][seg].conjugate());
      s += std::sin(h);
      c += std::cos(h);
    }
    r.heading = std::atan2(s, c);
    r.refined = true;
    BodyCalibration::Imu& ci = cal.imus[i];
    ci.segment_to_sensor = fit->segment_to_sensor;
    ci.heading = r.heading;
    ci.calibrated = true;
  }
  replace_heading_outliers(fuser.config(), options.max_heading_deviation_rad, cal, out);
  fuser.set_body_calibration(cal);
  return out;
}

}  // namespace demtrack::fusion
