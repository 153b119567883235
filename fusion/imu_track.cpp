#include "fusion/imu_track.hpp"

#include <algorithm>
#include <cmath>

#include "fusion/dem.hpp"

namespace demtrack::fusion {
namespace {

bool finite(const Eigen::Vector3d& v) { return v.allFinite(); }

}  // namespace

ImuTrack::ImuTrack(ImuTrackOptions options) : options_(options), filter_(options.sample_period_s) {}

void ImuTrack::start_mag_calibration() { mag_fit_.emplace(); }

std::optional<MagSphere> ImuTrack::finish_mag_calibration(const MagSphereOptions& o,
                                                          std::string* error) {
  if (!mag_fit_) {
    if (error) *error = "no magnetometer calibration started";
    return std::nullopt;
  }
  auto sphere = mag_fit_->fit(o, error);
  mag_fit_.reset();
  if (!sphere) return std::nullopt;
  mag_offset_ = sphere->offset;
  mag_correction_ = sphere->correction;
  filter_.restart_heading_average();
  return sphere;
}

Eigen::Quaterniond ImuTrack::to_enu(EarthFrame f) {
  switch (f) {
    case EarthFrame::enu: return Eigen::Quaterniond::Identity();
    // NED → ENU: x_e = y_n, y_e = x_n, z_e = −z_n.
    case EarthFrame::ned: {
      Eigen::Matrix3d m;
      m << 0, 1, 0, 1, 0, 0, 0, 0, -1;
      return Eigen::Quaterniond(m);
    }
    // NWU → ENU: x_e = −y_w, y_e = x_w, z_e = z_w.
    case EarthFrame::nwu: {
      Eigen::Matrix3d m;
      m << 0, -1, 0, 1, 0, 0, 0, 0, 1;
      return Eigen::Quaterniond(m);
    }
  }
  return Eigen::Quaterniond::Identity();
}

void ImuTrack::push(const ImuSample& s, const ExplainAccel& explain) {
  const std::int64_t t = s.device_ns ? clock_.map(*s.device_ns, s.host_ns) : s.host_ns;
  if (!history_.empty() && t <= history_.back().t_ns) {
    ++ignored_;  // out of order or duplicate
    return;
  }
  ImuState st;
  st.t_ns = t;
  if (options_.use_device_orientation) {
    if (!s.orientation || !s.orientation->coeffs().allFinite()) {
      ++ignored_;
      return;
    }
    st.orientation = (to_enu(s.frame) * *s.orientation).normalized();
    st.omega = s.gyro && finite(*s.gyro) ? *s.gyro : Eigen::Vector3d::Zero();
  } else {
    if (!s.gyro || !s.accel || !finite(*s.gyro) || !finite(*s.accel)) {
      ++ignored_;
      return;
    }
    std::optional<Eigen::Vector3d> corrected;
    if (options_.use_magnetometer && s.mag && finite(*s.mag)) {
      corrected = mag_correction_ * (*s.mag - mag_offset_);
    }
    const Eigen::Vector3d* mag = corrected ? &*corrected : nullptr;
    const Eigen::Quaterniond* delta_q = s.delta_q ? &*s.delta_q : nullptr;
    // A zero reading is a dead sensor, which the filter counts and skips:
    // it stays zero.
    Eigen::Vector3d acc = *s.accel;
    if (explain && acc.squaredNorm() > 0.0) acc -= explain(t, *s.gyro - filter_.gyro_bias());
    filter_.update(t, *s.gyro, acc, mag, delta_q);
    // With the orientation the filter now has from gyroscope and
    // accelerometer alone, for the fit's world-frame trim and its gravity
    // alignment.
    if (mag_fit_ && corrected) mag_fit_->add(*s.mag, filter_.orientation_6d());
    st.orientation = filter_.orientation();
    st.omega = *s.gyro - filter_.gyro_bias();
  }
  history_.push_back(st);
  while (history_.size() > options_.history) history_.pop_front();
}

std::optional<std::int64_t> ImuTrack::newest_ns() const {
  if (history_.empty()) return std::nullopt;
  return history_.back().t_ns;
}

std::optional<ImuQuery> ImuTrack::at(std::int64_t t_ns) const {
  if (history_.empty()) return std::nullopt;
  const ImuState& newest = history_.back();
  ImuQuery q;
  if (t_ns >= newest.t_ns) {
    q.age_ns = t_ns - newest.t_ns;
    if (q.age_ns > options_.max_prediction_ns) return std::nullopt;
    q.state = newest;
    q.state.t_ns = t_ns;
    if (q.age_ns == 0) {
      q.source = PoseSource::exact;
    } else {
      // The body-frame rate runs on with the angular acceleration α of the
      // last two samples, for at most one sample interval (a frame falls
      // due up to an interval after the newest sample of a tracker, so a
      // rate held constant would lag the motion by that age; beyond it, a
      // dropout, α is no longer known): ω(s) = ω + α·min(s, Δα), and
      // q(t + Δ) = q(t) ⊗ exp(∫₀^Δ ω(s) ds).
      const double dt = static_cast<double>(q.age_ns) * 1e-9;
      Eigen::Vector3d alpha = Eigen::Vector3d::Zero();
      double dt_alpha = 0;
      if (history_.size() >= 2) {
        const ImuState& prev = history_[history_.size() - 2];
        const double interval = static_cast<double>(newest.t_ns - prev.t_ns) * 1e-9;
        if (interval > 0 && interval <= 2 * options_.sample_period_s) {
          alpha = (newest.omega - prev.omega) / interval;
          dt_alpha = std::min(dt, interval);
        }
      }
      const Eigen::Vector3d turned = newest.omega * dt + alpha * (dt_alpha * (dt - 0.5 * dt_alpha));
      q.state.omega = newest.omega + alpha * dt_alpha;
      q.state.orientation = (newest.orientation * dem::exp_rot(turned)).normalized();
      q.source = PoseSource::predicted;
    }
    return q;
  }
  if (t_ns <= history_.front().t_ns) {
    q.state = history_.front();
    q.source = t_ns == history_.front().t_ns ? PoseSource::exact : PoseSource::held;
    return q;
  }
  const auto after = std::upper_bound(history_.begin(), history_.end(), t_ns,
                                      [](std::int64_t v, const ImuState& s) { return v < s.t_ns; });
  const auto before = after - 1;
  if (before->t_ns == t_ns) {
    q.state = *before;
    q.source = PoseSource::exact;
    return q;
  }
  const double w =
      static_cast<double>(t_ns - before->t_ns) / static_cast<double>(after->t_ns - before->t_ns);
  q.state.t_ns = t_ns;
  q.state.orientation = before->orientation.slerp(w, after->orientation).normalized();
  q.state.omega = before->omega + (after->omega - before->omega) * w;
  q.source = PoseSource::interpolated;
  return q;
}

}  // namespace demtrack::fusion
