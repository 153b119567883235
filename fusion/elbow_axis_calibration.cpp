#include "fusion/elbow_axis_calibration.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <cstdio>
#include <string>

#include "fusion/yaw.hpp"

namespace demtrack::fusion {
namespace {

using Eigen::AngleAxisd;
using Eigen::Quaterniond;
using Eigen::Vector3d;

double angle_between(const Vector3d& a, const Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

const char* side_name(skel::Side s) { return s == skel::Side::left ? "left" : "right"; }

skel::JointIndex upper_arm(skel::Side s) {
  return skel::joint(s == skel::Side::left ? skel::BodyJoint::left_upper_arm
                                           : skel::BodyJoint::right_upper_arm);
}
skel::JointIndex forearm(skel::Side s) {
  return skel::joint(s == skel::Side::left ? skel::BodyJoint::left_forearm
                                           : skel::BodyJoint::right_forearm);
}

}  // namespace

Vector3d elbow_flexion_axis(const skel::Skeleton& s, skel::Side side, double forearm_twist) {
  // The rotation between two flexion angles, seen from the forearm frame,
  // is a pure rotation about the flexion axis there.
  constexpr double kStep = 0.5;  // rad; any non-zero step gives the same axis
  std::array<Quaterniond, skel::kJointCount> a, b;
  a.fill(Quaterniond::Identity());
  b.fill(Quaterniond::Identity());
  anat::ArmAngles arm;
  arm.forearm_twist = forearm_twist;
  anat::set_arm(s, side, arm, a);
  arm.elbow_flexion = kStep;
  anat::set_arm(s, side, arm, b);
  const skel::JointIndex f = forearm(side);
  const AngleAxisd d(a[f].conjugate() * b[f]);
  return (d.angle() >= 0 ? d.axis() : Vector3d(-d.axis())).normalized();
}

Vector3d relative_rate_in_forearm(const ImuState& upper, const BodyCalibration::Imu& upper_cal,
                                  const ImuState& fore, const BodyCalibration::Imu& fore_cal) {
  // Upper arm rate: sensor → its earth frame → W → the forearm's earth
  // frame → the forearm sensor frame.
  const Quaterniond upper_to_fore = fore.orientation.conjugate() * yaw(fore_cal.heading) *
                                    yaw(-upper_cal.heading) * upper.orientation;
  return fore.omega - upper_to_fore * upper.omega;
}

void ElbowAxisEstimator::add(const Vector3d& w) {
  if (!w.allFinite()) {
    ++rejected_;
    return;
  }
  scatter_ += w * w.transpose();
  ++n_;
}

std::optional<ElbowAxis> ElbowAxisEstimator::estimate(const Vector3d& reference,
                                                      const ElbowAxisOptions& o,
                                                      std::string* error) const {
  auto fail = [&](std::string m) -> std::optional<ElbowAxis> {
    if (error) *error = std::move(m);
    return std::nullopt;
  };
  if (n_ < o.min_samples || n_ == 0)
    return fail("too few rate samples (" + std::to_string(n_) + ", need " +
                std::to_string(o.min_samples) + ")");
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(scatter_);
  if (eig.info() != Eigen::Success) return fail("eigen decomposition failed");
  const Eigen::Vector3d lambda = eig.eigenvalues();  // ascending
  const double total = lambda.sum();
  ElbowAxis r;
  r.samples = n_;
  r.rms_rate = std::sqrt(std::max(0.0, lambda(2)) / static_cast<double>(n_));
  r.dominance = total > 0 ? lambda(2) / total : 0.0;
  if (!(r.rms_rate >= o.min_rms_rate)) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "too little elbow motion (rms %.3f rad/s, need %.3f)",
                  r.rms_rate, o.min_rms_rate);
    return fail(buf);
  }
  if (!(r.dominance >= o.min_dominance)) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "no single rotation axis (dominance %.3f, need %.3f)",
                  r.dominance, o.min_dominance);
    return fail(buf);
  }
  r.axis = eig.eigenvectors().col(2).normalized();
  if (r.axis.dot(reference) < 0) r.axis = -r.axis;
  return r;
}

double angle_about(const Vector3d& about, const Vector3d& from, const Vector3d& to) {
  const Vector3d u = about.normalized();
  const Vector3d a = from - u * u.dot(from);
  const Vector3d b = to - u * u.dot(to);
  if (a.squaredNorm() < 1e-18 || b.squaredNorm() < 1e-18) return 0.0;
  return std::atan2(u.dot(a.cross(b)), a.dot(b));
}

ElbowRefinement refine_forearm_mounting(BodyCalibration::Imu& cal, const ElbowAxis& measured,
                                        const Vector3d& axis_segment,
                                        const Quaterniond& static_segment_to_w,
                                        const Vector3d& bone_axis, bool heading_free) {
  ElbowRefinement r;
  r.measured = measured;
  const Quaterniond c = cal.segment_to_sensor.normalized();
  r.misfit_before = angle_between(c * axis_segment, measured.axis);
  // The measured axis in the segment frame the calibration implies now.
  const Vector3d m = c.conjugate() * measured.axis;
  // 6D: the world vertical of the static pose, in the segment frame; a
  // rotation about it together with the same change of heading leaves
  // yaw(−h) q_earth,sensor C = static orientation unchanged.
  const Vector3d about =
      heading_free ? Vector3d(static_segment_to_w.conjugate() * Vector3d::UnitZ()) : bone_axis;
  r.correction = angle_about(about, axis_segment, m);
  cal.segment_to_sensor =
      (c * Quaterniond(AngleAxisd(r.correction, about.normalized()))).normalized();
  if (heading_free) cal.heading = std::remainder(cal.heading + r.correction, 2.0 * M_PI);
  r.misfit_after = angle_between(cal.segment_to_sensor * axis_segment, measured.axis);
  return r;
}

std::array<Quaterniond, skel::kJointCount> posture_orientations(const skel::Skeleton& s,
                                                                const anat::PostureAngles& p) {
  std::array<Quaterniond, skel::kJointCount> local;
  local.fill(Quaterniond::Identity());
  anat::set_spine(p.spine, local);
  for (const skel::Side side : {skel::Side::left, skel::Side::right})
    anat::set_arm(s, side, p.arms[static_cast<std::size_t>(side)], local);
  std::array<Quaterniond, skel::kJointCount> world;
  for (const skel::JointIndex j : s.kinematic_order()) {
    const skel::JointIndex parent = s.info(j).parent;
    world[j] = parent == skel::kNoParent ? local[j] : (world[parent] * local[j]).normalized();
  }
  return world;
}

ElbowAxisCalibration::ElbowAxisCalibration(const Fuser& fuser, ElbowAxisOptions options)
    : options_(options) {
  const auto& imus = fuser.config().imus;
  for (const skel::Side side : {skel::Side::left, skel::Side::right}) {
    SideState& st = sides_[static_cast<std::size_t>(side)];
    for (std::size_t i = 0; i < imus.size(); ++i) {
      if (imus[i].segment == upper_arm(side) && st.upper < 0) st.upper = static_cast<int>(i);
      if (imus[i].segment == forearm(side) && st.forearm < 0) st.forearm = static_cast<int>(i);
    }
  }
}

void ElbowAxisCalibration::sample(const Fuser& fuser, std::int64_t t_ns) {
  const BodyCalibration& cal = fuser.body_calibration();
  for (SideState& st : sides_) {
    if (st.upper < 0 || st.forearm < 0) continue;
    const auto u = static_cast<std::size_t>(st.upper);
    const auto f = static_cast<std::size_t>(st.forearm);
    if (u >= cal.imus.size() || f >= cal.imus.size()) continue;
    if (!cal.imus[u].calibrated || !cal.imus[f].calibrated) continue;
    const auto qu = fuser.imu_track(u).at(t_ns);
    const auto qf = fuser.imu_track(f).at(t_ns);
    if (!qu || !qf) continue;
    st.estimator.add(relative_rate_in_forearm(qu->state, cal.imus[u], qf->state, cal.imus[f]));
  }
}

std::vector<std::string> ElbowAxisCalibration::apply(Fuser& fuser,
                                                     const anat::PostureAngles& static_pose) {
  std::vector<std::string> messages;
  BodyCalibration cal = fuser.body_calibration();
  const auto expected = posture_orientations(fuser.skeleton(), static_pose);
  bool changed = false;
  for (const skel::Side side : {skel::Side::left, skel::Side::right}) {
    const SideState& st = sides_[static_cast<std::size_t>(side)];
    if (st.upper < 0 || st.forearm < 0) continue;
    const auto f = static_cast<std::size_t>(st.forearm);
    const std::string who = std::string("elbow ") + side_name(side) + ": ";
    if (f >= cal.imus.size() || !cal.imus[f].calibrated) {
      messages.push_back(who + "forearm IMU not calibrated by a static pose first");
      continue;
    }
    const skel::JointIndex fj = forearm(side);
    const double twist = static_pose.arms[static_cast<std::size_t>(side)].forearm_twist;
    const Vector3d axis_segment = elbow_flexion_axis(fuser.skeleton(), side, twist);
    std::string error;
    const auto axis =
        st.estimator.estimate(cal.imus[f].segment_to_sensor * axis_segment, options_, &error);
    if (!axis) {
      messages.push_back(who + error);
      continue;
    }
    const ImuBinding& b = fuser.config().imus[f];
    const bool heading_free = !b.track.use_magnetometer && !b.track.use_device_orientation;
    result_[static_cast<std::size_t>(side)] =
        refine_forearm_mounting(cal.imus[f], *axis, axis_segment, expected[fj],
                                fuser.skeleton().info(fj).bone_axis, heading_free);
    changed = true;
  }
  if (changed) fuser.set_body_calibration(cal);
  return messages;
}

}  // namespace demtrack::fusion
