#include "fusion/fuser.hpp"

#include <cmath>
#include <utility>

#include "fusion/dem.hpp"
#include "fusion/yaw.hpp"

namespace demtrack::fusion {
namespace {

using Eigen::Quaterniond;
using Eigen::Vector3d;

// Filtered glove states kept for smoothing and interpolation (≈ 0.1 s at
// 75 Hz), and raw samples kept for filtering again with a new mapping
// (≈ 0.2 s: long enough for the rate filter to settle).
constexpr std::size_t kGloveStatesKept = 8;
constexpr std::size_t kGloveSamplesKept = 16;

std::vector<skel::JointIndex> imu_segments(const std::vector<ImuBinding>& imus) {
  std::vector<skel::JointIndex> out;
  out.reserve(imus.size());
  for (const ImuBinding& b : imus) out.push_back(b.segment);
  return out;
}

// The twist angle about +z of a rotation (its heading).
double heading_of(const Quaterniond& q) { return 2.0 * std::atan2(q.z(), q.w()); }

// Expected segment orientations (segment → W) for a posture, facing +y.
std::array<dem::DualQuat, skel::kJointCount> posture_world(const skel::Skeleton& s,
                                                           const anat::PostureAngles& p) {
  std::array<Quaterniond, skel::kJointCount> local;
  local.fill(Quaterniond::Identity());
  anat::set_spine(p.spine, local);
  for (const skel::Side side : {skel::Side::left, skel::Side::right}) {
    anat::set_arm(s, side, p.arms[static_cast<std::size_t>(side)], local);
  }
  std::array<dem::DualQuat, skel::kJointCount> world;
  skel::forward_kinematics(
      s, dem::from_rotation_translation(Quaterniond::Identity(), Vector3d::Zero()), local, world);
  return world;
}

}  // namespace

Fuser::Fuser(FuserConfig config)
    : config_(std::move(config)),
      skeleton_(skel::Skeleton::from_measurements(config_.body)),
      segment_accel_(skeleton_, imu_segments(config_.imus), config_.sensor_lever_fraction),
      assembler_(config_, skeleton_) {
  for (std::size_t i = 0; i < config_.imus.size(); ++i) {
    imus_.push_back(std::make_unique<ImuTrack>(config_.imus[i].track));
  }
  calibration_.imus.resize(config_.imus.size());
  for (GloveTrack& g : gloves_) g.filter = GloveRateFilter(config_.glove_filter);
  for (const GloveBinding& g : config_.gloves)
    gloves_[static_cast<std::size_t>(g.side)].bound = true;
}

std::optional<std::size_t> Fuser::imu_binding(const std::string& device,
                                              std::uint8_t sensor) const {
  for (std::size_t i = 0; i < config_.imus.size(); ++i) {
    if (config_.imus[i].device_id == device && config_.imus[i].sensor == sensor) return i;
  }
  return std::nullopt;
}

void Fuser::push(const ImuSample& s) {
  ++counters_.imu_samples;
  const auto b = imu_binding(s.device_id, s.sensor);
  if (!b) {
    ++counters_.unbound_samples;
    return;
  }
  const std::uint64_t before = imus_[*b]->ignored();
  if (config_.segment_acceleration && !config_.imus[*b].track.use_device_orientation) {
    const std::size_t i = *b;
    imus_[i]->push(
        s, [this, i](std::int64_t t, const Vector3d& rate) { return explained_accel(i, t, rate); });
  } else {
    imus_[*b]->push(s);
  }
  if (imus_[*b]->ignored() != before) ++counters_.rejected_samples;
}

Eigen::Vector3d Fuser::explained_accel(std::size_t b, std::int64_t t_ns, const Vector3d& rate) {
  const BodyCalibration::Imu& c = calibration_.imus[b];
  // Before the calibration the profile's nominal mounting stands in: the
  // sensor's own turn about its joint needs only roughly where the bone
  // is (segment_acceleration.hpp on lever errors); the chain needs W.
  const Quaterniond segment_to_sensor =
      c.calibrated ? c.segment_to_sensor : config_.imus[b].nominal_sensor_to_segment.conjugate();
  std::optional<Quaterniond> sensor_to_w;
  if (c.calibrated) {
    if (const auto q = imus_[b]->at(t_ns)) sensor_to_w = yaw(-c.heading) * q->state.orientation;
  }
  return segment_accel_.predict(b, t_ns, rate, segment_to_sensor, sensor_to_w);
}

void Fuser::push(const GloveSample& s) {
  ++counters_.glove_samples;
  const GloveBinding* binding = nullptr;
  for (const GloveBinding& g : config_.gloves) {
    if (g.device_id == s.device_id) binding = &g;
  }
  if (!binding) {
    ++counters_.unbound_samples;
    return;
  }
  GloveTrack& g = gloves_[static_cast<std::size_t>(binding->side)];
  for (std::size_t i = 0; i < kGloveSensorCount; ++i) {
    if (s.present.test(i) && !std::isfinite(s.normalized[i])) {
      ++counters_.rejected_samples;
      return;
    }
  }
  if (!g.history.empty() && s.host_ns <= g.history.back().t_ns) {
    ++counters_.rejected_samples;
    return;
  }
  g.samples.push_back(s);
  while (g.samples.size() > kGloveSamplesKept) g.samples.pop_front();
  if (!g.filtered_with.maps_like(g.calibration)) {
    refilter(g);
    return;
  }
  filter_sample(g, s);
}

void Fuser::filter_sample(GloveTrack& g, const GloveSample& s) const {
  if (config_.glove_sensor_noise > 0) {
    GloveCalibration::AngleNoise noise{};
    const anat::HandAngles angles = g.calibration.angles(s, config_.glove_sensor_noise, noise);
    g.history.push_back(g.filter.update(s.host_ns, angles, &noise));
  } else {
    g.history.push_back(g.filter.update(s.host_ns, g.calibration.angles(s)));
  }
  while (g.history.size() > kGloveStatesKept) g.history.pop_front();
}

void Fuser::refilter(GloveTrack& g) const {
  g.filtered_with = g.calibration;
  g.filter.reset();
  g.history.clear();
  for (const GloveSample& s : g.samples) filter_sample(g, s);
}

std::optional<GloveSample> Fuser::latest_glove(skel::Side side) const {
  const GloveTrack& g = gloves_[static_cast<std::size_t>(side)];
  if (g.samples.empty()) return std::nullopt;
  return g.samples.back();
}

std::optional<GloveState> Fuser::glove_at(const GloveTrack& g, std::int64_t t,
                                          PoseSource* source) const {
  if (g.history.empty()) return std::nullopt;
  const GloveState& newest = g.history.back();
  if (t >= newest.t_ns) {
    if (t - newest.t_ns > config_.glove_max_prediction_ns) return std::nullopt;
    *source = t == newest.t_ns ? PoseSource::exact : PoseSource::predicted;
  } else if (t < g.history.front().t_ns) {
    *source = PoseSource::held;
    return g.history.front();
  } else {
    *source = PoseSource::interpolated;
    for (const GloveState& s : g.history) {
      if (s.t_ns == t) *source = PoseSource::exact;
    }
  }
  return g.filter.at(g.history, t);
}

std::optional<std::string> Fuser::calibrate(const anat::PostureAngles& posture, std::int64_t t_ns) {
  const auto expected = posture_world(skeleton_, posture);
  struct Seen {
    Quaterniond q_ws;
    double heading;
  };
  std::vector<std::optional<Seen>> seen(imus_.size());
  std::string missing;
  double sin_sum = 0, cos_sum = 0;
  for (std::size_t i = 0; i < imus_.size(); ++i) {
    const auto q = imus_[i]->at(t_ns);
    if (!q) {
      missing += (missing.empty() ? "" : ", ") + config_.imus[i].device_id;
      continue;
    }
    const ImuBinding& b = config_.imus[i];
    // W → sensor earth frame implied by this sensor with its nominal mounting.
    const Quaterniond body_to_earth = q->state.orientation *
                                      b.nominal_sensor_to_segment.conjugate() *
                                      expected[b.segment].real.conjugate();
    const double h = heading_of(body_to_earth);
    seen[i] = Seen{q->state.orientation, h};
    if (b.track.use_magnetometer || b.track.use_device_orientation) {
      sin_sum += std::sin(h);
      cos_sum += std::cos(h);
    }
  }
  const bool shared = sin_sum != 0 || cos_sum != 0;
  const double common = std::atan2(sin_sum, cos_sum);
  for (std::size_t i = 0; i < imus_.size(); ++i) {
    if (!seen[i]) continue;
    const ImuBinding& b = config_.imus[i];
    const bool earth_referenced = b.track.use_magnetometer || b.track.use_device_orientation;
    BodyCalibration::Imu& c = calibration_.imus[i];
    c.heading = earth_referenced && shared ? common : seen[i]->heading;
    c.segment_to_sensor =
        (seen[i]->q_ws.conjugate() * yaw(c.heading) * expected[b.segment].real).normalized();
    c.calibrated = true;
  }
  ++calibration_count_;
  if (!missing.empty()) return "calibration: no data from " + missing;
  return std::nullopt;
}

void Fuser::set_body_calibration(const BodyCalibration& c) {
  if (c.imus.size() == calibration_.imus.size()) {
    calibration_ = c;
    ++calibration_count_;
  }
}

void Fuser::sample(std::int64_t t_ns, FrameInputs& out) {
  ++counters_.frames;
  out.t_ns = t_ns;
  out.calibration = calibration_count_;
  // Calibrated segment orientations and world rates from the IMUs.
  out.imus.resize(imus_.size());
  for (std::size_t i = 0; i < imus_.size(); ++i) {
    FrameInputs::Segment& s = out.imus[i];
    s.valid = false;
    const BodyCalibration::Imu& c = calibration_.imus[i];
    if (!c.calibrated) continue;
    const auto q = imus_[i]->at(t_ns);
    if (!q) continue;
    const Quaterniond earth_to_w = yaw(-c.heading);
    s.q = (earth_to_w * q->state.orientation * c.segment_to_sensor).normalized();
    s.omega = earth_to_w * (q->state.orientation * q->state.omega);
    s.source = q->source;
    s.valid = true;
  }
  // Gloves at the frame time, and a little earlier for the finger rates.
  for (const skel::Side side : {skel::Side::left, skel::Side::right}) {
    const auto k = static_cast<std::size_t>(side);
    FrameInputs::Hand& h = out.hands[k];
    PoseSource src = PoseSource::invalid;
    const auto now = glove_at(gloves_[k], t_ns, &src);
    h.now.reset();
    h.before.reset();
    if (now) {
      // The assembler differences now and before over kFingerRateStep into
      // the joints' angular velocities: before from the filtered rate.
      h.now = now->angle;
      h.before = advance(*now, -static_cast<double>(FrameAssembler::kFingerRateStep) * 1e-9);
    }
    h.source = src;
  }
}

const Frame& Fuser::frame_at(std::int64_t t_ns) {
  sample(t_ns, inputs_);
  return assembler_.assemble(inputs_);
}

}  // namespace demtrack::fusion
