#include "fusion/segment_acceleration.hpp"

namespace demtrack::fusion {

using Eigen::Quaterniond;
using Eigen::Vector3d;

SegmentAcceleration::SegmentAcceleration(const skel::Skeleton& skeleton,
                                         std::span<const skel::JointIndex> segments,
                                         double lever_fraction)
    : states_(segments.size()) {
  links_.reserve(segments.size());
  for (const skel::JointIndex j : segments) {
    Link l;
    const skel::JointInfo& info = skeleton.info(j);
    l.lever = info.bone_axis * (lever_fraction * info.bone_length);
    // Joint frames at rest are all the body's frame, so the rest offsets
    // up the chain add up to the vector from the ancestor's joint.
    l.from_ancestor = info.rest_offset;
    for (skel::JointIndex p = info.parent; p != skel::kNoParent && !l.ancestor;
         p = skeleton.info(p).parent) {
      for (std::size_t k = 0; k < segments.size(); ++k) {
        if (segments[k] == p) {
          l.ancestor = k;
          break;
        }
      }
      if (!l.ancestor) l.from_ancestor += skeleton.info(p).rest_offset;
    }
    links_.push_back(l);
  }
}

std::optional<Vector3d> SegmentAcceleration::angular_acceleration(State& s, std::int64_t t_ns,
                                                                  const Vector3d& rate) {
  const std::int64_t step = t_ns - s.t_ns;
  if (s.rates == 0 || step <= 0 || step > kMaxRateStepNs) s.rates = 0;
  std::optional<Vector3d> alpha;
  const double dt = static_cast<double>(step) * 1e-9;
  // The second-order backward difference is the derivative at the sample
  // itself; the first-order one is that of half a period earlier, a lag
  // that, at the rates of a wave, leaves a tenth of the tangential term.
  if (s.rates >= 2) {
    alpha = (3.0 * rate - 4.0 * s.rate[0] + s.rate[1]) / (2.0 * dt);
  } else if (s.rates == 1) {
    alpha = (rate - s.rate[0]) / dt;
  }
  s.rate[1] = s.rate[0];
  s.rate[0] = rate;
  s.t_ns = t_ns;
  if (s.rates < 2) ++s.rates;
  return alpha;
}

Vector3d SegmentAcceleration::joint_acceleration(const Link& l, std::int64_t t_ns) const {
  if (!l.ancestor) return Vector3d::Zero();
  const State& a = states_[*l.ancestor];
  if (!a.chained || t_ns - a.t_ns > kMaxParentAgeNs || a.t_ns - t_ns > kMaxParentAgeNs) {
    return Vector3d::Zero();
  }
  const Vector3d r = a.segment_to_w * l.from_ancestor;
  // The ancestor's newest sample is up to a period older (or newer) than
  // this one: its rate carried on to this sample's time by its angular
  // acceleration (at a vigorous wave's 9 g, a 5 ms lag is a tenth).
  const Vector3d omega = a.omega_w + a.alpha_w * (static_cast<double>(t_ns - a.t_ns) * 1e-9);
  return a.joint_accel + a.alpha_w.cross(r) + omega.cross(omega.cross(r));
}

Vector3d SegmentAcceleration::predict(std::size_t i, std::int64_t t_ns, const Vector3d& rate,
                                      const Quaterniond& segment_to_sensor,
                                      const std::optional<Quaterniond>& sensor_to_w) {
  State& s = states_[i];
  const Link& l = links_[i];
  if (!rate.allFinite()) {
    s.rates = 0;
    s.chained = false;
    return Vector3d::Zero();
  }
  const std::optional<Vector3d> alpha_or = angular_acceleration(s, t_ns, rate);
  if (!alpha_or) {
    s.chained = false;
    return Vector3d::Zero();
  }
  const Vector3d& alpha = *alpha_or;
  const Vector3d p = segment_to_sensor * l.lever;
  Vector3d a = alpha.cross(p) + rate.cross(rate.cross(p));
  s.chained = sensor_to_w.has_value();
  if (sensor_to_w) {
    const Vector3d joint = joint_acceleration(l, t_ns);
    a += sensor_to_w->conjugate() * joint;
    s.joint_accel = joint;
    s.omega_w = *sensor_to_w * rate;
    s.alpha_w = *sensor_to_w * alpha;
    s.segment_to_w = (*sensor_to_w * segment_to_sensor).normalized();
  }
  // A limb does not reach this; a rate spike's difference does, and would
  // otherwise be subtracted from a good accelerometer reading.
  if (!(a.squaredNorm() <= kMaxPrediction * kMaxPrediction)) return Vector3d::Zero();
  return a;
}

}  // namespace demtrack::fusion
