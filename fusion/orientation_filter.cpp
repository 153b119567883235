#include "fusion/orientation_filter.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>

#include "fusion/dem_core.hpp"

namespace demtrack::fusion {

namespace {

constexpr double kPi = std::numbers::pi;

double wrap_angle(double a) {
  // Into (-pi, pi]; inputs are at most a few pi, so no loop is needed.
  a = std::remainder(a, 2.0 * kPi);
  return a == -kPi ? kPi : a;
}

double valid_period(double ts) { return (std::isfinite(ts) && ts > 0.0) ? ts : 0.01; }

}  // namespace

OrientationFilter::OrientationFilter(double sample_period_s, const OrientationFilterParams& params)
    : params_(params),
      ts_(valid_period(sample_period_s)),
      acc_lp_(butterworth_lowpass(params.tau_acc_s, ts_), params.tau_acc_s, ts_),
      excursion_(params.acc_excursion_rewind_s, params.acc_excursion_hold_s, ts_),
      bias_(params, ts_),
      rest_(params, ts_),
      mag_dist_(params, ts_),
      heading_gate_(params),
      k_mag_(params.tau_mag_s > 0.0 ? 1.0 - std::exp(-ts_ / params.tau_mag_s) : 1.0) {}

void OrientationFilter::update(std::int64_t t_ns, const Eigen::Vector3d& gyro,
                               const Eigen::Vector3d& acc, const Eigen::Vector3d* mag,
                               const Eigen::Quaterniond* delta_q) {
  ++counters_.samples;
  double dt = ts_;
  if (last_t_ns_) {
    if (t_ns <= *last_t_ns_) {
      ++counters_.non_monotonic_time;
      return;
    }
    dt = static_cast<double>(t_ns - *last_t_ns_) * 1e-9;
  }
  last_t_ns_ = t_ns;
  if (dt > params_.max_gap_s) {
    ++counters_.time_gaps;
    dt = ts_;
    rest_.restart_timer();
  }
  step(dt, gyro, acc, mag, delta_q);
}

void OrientationFilter::update_dt(double dt_s, const Eigen::Vector3d& gyro,
                                  const Eigen::Vector3d& acc, const Eigen::Vector3d* mag,
                                  const Eigen::Quaterniond* delta_q) {
  ++counters_.samples;
  if (!std::isfinite(dt_s) || dt_s <= 0.0) {
    ++counters_.bad_dt;
    return;
  }
  if (dt_s > params_.max_gap_s) {
    ++counters_.time_gaps;
    dt_s = ts_;
    rest_.restart_timer();
  }
  step(dt_s, gyro, acc, mag, delta_q);
}

void OrientationFilter::step(double dt, const Eigen::Vector3d& gyro, const Eigen::Vector3d& acc,
                             const Eigen::Vector3d* mag, const Eigen::Quaterniond* delta_q) {
  if (!gyro.allFinite()) {
    ++counters_.non_finite_gyro;
    return;
  }
  ++counters_.used;
  bias_.predict(dt);
  const Eigen::Vector3d rate_before_gap = last_gyro_.value_or(gyro);
  last_gyro_ = gyro;
  if (usable_delta_q(delta_q)) {
    // The increment covers the last nominal period; a longer step lost
    // samples before it, whose rotation only the rates around the gap can
    // stand in for: the rate at the gap's middle, interpolated between the
    // sample before it and the increment's mean rate (half a period after
    // the gap), instead of the newest rate alone, which over one lost
    // sample of a 1440 °/s swing turned a simulated forearm 15° off.
    if (dt > 1.5 * ts_) {
      const double lost = dt - ts_;
      const double w = 0.5 * lost / (lost + 0.5 * ts_);
      integrate_gyro(rate_before_gap + w * (mean_rate(*delta_q) - rate_before_gap), lost);
    }
    integrate_delta_q(*delta_q);
  } else {
    integrate_gyro(gyro, dt);
  }

  bool acc_ok = acc.allFinite();
  if (!acc_ok) {
    ++counters_.non_finite_acc;
  } else if (acc.squaredNorm() == 0.0) {
    ++counters_.zero_acc;
    acc_ok = false;
  } else if (params_.acc_max_m_s2 > 0.0 &&
             acc.squaredNorm() > params_.acc_max_m_s2 * params_.acc_max_m_s2) {
    ++counters_.implausible_acc;
    acc_ok = false;
    if (auto before = excursion_.beyond_range()) {
      acc_lp_ = before->acc_lp;
      q_acc_ = before->q_acc;
      ++counters_.acc_excursions;
    }
  } else if (excursion_.holding(dt)) {
    ++counters_.acc_held;
    acc_ok = false;
  }
  if (acc_ok) {
    excursion_.remember({acc_lp_, q_acc_});
    const bool rest = params_.rest_bias_estimation && rest_.update(gyro, acc, dt);
    const Eigen::Vector3d rate = correct_inclination(acc, dt);
    const Eigen::Matrix3d r = orientation_6d().toRotationMatrix();
    if (rest) {
      bias_.update_rest(rest_.gyro_lowpass());
      bias_.update_motion(r, rate, false);
    } else {
      bias_.update_motion(r, rate, params_.motion_bias_estimation && acc_lp_.settled());
    }
  } else {
    rest_.restart_timer();  // rest needs both sensors
  }

  if (mag != nullptr) {
    if (!mag->allFinite()) {
      ++counters_.non_finite_mag;
    } else if (mag->squaredNorm() == 0.0) {
      ++counters_.zero_mag;
    } else {
      correct_heading(*mag, (gyro - bias_.bias()).norm(), dt);
    }
  }
}

Eigen::Vector3d OrientationFilter::mean_rate(const Eigen::Quaterniond& delta_q) const {
  return dem::log_rot(delta_q.normalized()) / ts_;
}

void OrientationFilter::integrate_gyro(const Eigen::Vector3d& gyro, double dt) {
  // Body-frame increment: right-multiplied onto sensor -> I.
  q_gyr_ = (q_gyr_ * dem::exp_rot((gyro - bias_.bias()) * dt)).normalized();
}

bool OrientationFilter::usable_delta_q(const Eigen::Quaterniond* delta_q) {
  if (delta_q == nullptr) return false;
  // Devices send unit quaternions to their precision (float32: ~1e-7;
  // int16 fixed point: ~1e-4); anything further off is not an increment.
  const double n2 = delta_q->squaredNorm();
  if (!delta_q->coeffs().allFinite() || std::abs(n2 - 1.0) > 1e-3) {
    ++counters_.invalid_delta_q;
    return false;
  }
  return true;
}

void OrientationFilter::integrate_delta_q(const Eigen::Quaterniond& delta_q) {
  // Δq includes the bias's rotation b·T; remove it on the right (the bias
  // is small against the increment's own non-commutativity).
  const Eigen::Quaterniond unbias = dem::exp_rot(-bias_.bias() * ts_);
  q_gyr_ = (q_gyr_ * delta_q.normalized() * unbias).normalized();
}

Eigen::Vector3d OrientationFilter::correct_inclination(const Eigen::Vector3d& acc, double dt) {
  const Eigen::Vector3d acc_i = q_gyr_ * acc;
  const Eigen::Vector3d& lp = acc_lp_.step(acc_i);
  Eigen::Vector3d a = q_acc_ * lp;
  const double n = a.norm();
  if (!(n > 0.0) || !std::isfinite(n)) return Eigen::Vector3d::Zero();
  a /= n;
  // Smallest rotation taking the filtered gravity direction a to +z: axis
  // a x e_z = (a_y, -a_x, 0), angle acos(a_z).
  Eigen::Quaterniond corr;
  const double qw = std::sqrt(std::max(0.0, 0.5 * (a.z() + 1.0)));
  if (qw > 1e-6) {
    corr = Eigen::Quaterniond(qw, 0.5 * a.y() / qw, -0.5 * a.x() / qw, 0.0);
  } else {
    corr = Eigen::Quaterniond(0.0, 1.0, 0.0, 0.0);  // upside down: any horizontal axis
  }
  corr.normalize();
  q_acc_ = (corr * q_acc_).normalized();

  const double vn = corr.vec().norm();
  if (vn <= 0.0 || dt <= 0.0) return Eigen::Vector3d::Zero();
  const double angle = 2.0 * std::atan2(vn, corr.w());
  return corr.vec() * (angle / (vn * dt));
}

void OrientationFilter::correct_heading(const Eigen::Vector3d& mag, double gyro_norm, double dt) {
  const Eigen::Vector3d m = orientation_6d() * mag;  // in E_i
  const double norm = m.norm();
  const double horizontal = std::hypot(m.x(), m.y());
  const double dip = std::atan2(-m.z(), horizontal);
  const bool disturbed =
      params_.mag_disturbance_rejection && mag_dist_.update(norm, dip, gyro_norm, dt);
  if (!(horizontal > 1e-9 * norm)) return;  // field vertical: no heading information

  // Heading offset that turns the horizontal field to north (+y).
  const double measured = std::atan2(m.x(), m.y());
  const double error = wrap_angle(measured - delta_);

  double k = k_mag_;
  if (params_.mag_disturbance_rejection) {
    if (disturbed) {
      if (mag_reject_time_s_ <= params_.mag_max_rejection_time_s) {
        mag_reject_time_s_ += dt;
        k = 0.0;
      } else {
        k /= params_.mag_rejection_factor;
      }
    } else {
      mag_reject_time_s_ = std::max(mag_reject_time_s_ - params_.mag_rejection_factor * dt, 0.0);
    }
  }
  // Fast first heading: the median of the first tau_mag seconds'
  // headings (HeadingMedian: a field from the side that the detector
  // cannot see moves it far less than a mean), so there is a heading at
  // all before any field is accepted. The average spans one homogeneous field only, or a tool
  // brought near the sensor while the first heading forms shifts it for good. Before a reference is
  // accepted, that is the first field seen (disturbances come and go, so the field at start-up is
  // the better guess); once one is accepted, disturbed samples are left out, as later on, and if
  // the accepted field is not the first one (the sensor started next to a magnet) the average
  // starts again in it.
  std::optional<double> first_step;  // the first heading's median, while it forms
  if (k_mag_init_ > 0.0) {
    bool use = true;
    if (params_.mag_disturbance_rejection) {
      if (!mag_dist_.has_reference()) {
        use = mag_dist_.matches_first_field();
      } else {
        if (!mag_had_reference_ && !mag_dist_.reference_is_first_field()) {
          k_mag_init_ = 1.0;
          mag_init_time_s_ = 0.0;
          ++counters_.mag_init_restarts;
        }
        use = !disturbed;
      }
    }
    if (use) {
      if (k_mag_init_ == 1.0) first_heading_.reset();
      const double median = first_heading_.add(measured);
      first_step = wrap_angle(median - delta_);
      k = std::max(k, k_mag_init_);
      k_mag_init_ = k_mag_init_ / (k_mag_init_ + 1.0);
    } else {
      k = 0.0;
      ++counters_.mag_init_skipped;
    }
    mag_init_time_s_ += dt;
    if (mag_init_time_s_ >= params_.tau_mag_s) k_mag_init_ = 0.0;
  }
  // Past the first heading, in a field the detector accepts: a heading
  // innovation that appears too fast for gyro drift is a transient field.
  if (k_mag_init_ == 0.0 && k > 0.0 && !disturbed && params_.mag_disturbance_rejection &&
      !heading_gate_.pass(error, dt)) {
    k = 0.0;
    ++counters_.mag_innovation_held;
  }
  mag_had_reference_ = mag_dist_.has_reference();
  const double step = first_step ? *first_step : k * error;
  delta_ = wrap_angle(delta_ + step);
  mag_used_ = true;

  // The heading low-pass only matches the bias model while the correction
  // runs at its normal gain: undisturbed, past the initial averaging, moving.
  const bool normal = k == k_mag_ && !disturbed && !rest_.at_rest();
  normal_heading_time_s_ = normal ? normal_heading_time_s_ + dt : 0.0;
  bias_.update_heading(orientation_6d().toRotationMatrix(), step / dt,
                       params_.mag_bias_estimation && params_.motion_bias_estimation &&
                           normal_heading_time_s_ >= params_.tau_mag_s);
}

Eigen::Quaterniond OrientationFilter::orientation_6d() const {
  return (q_acc_ * q_gyr_).normalized();
}

Eigen::Quaterniond OrientationFilter::orientation_9d() const {
  const Eigen::Quaterniond qd(std::cos(0.5 * delta_), 0.0, 0.0, std::sin(0.5 * delta_));
  return (qd * orientation_6d()).normalized();
}

Eigen::Quaterniond OrientationFilter::orientation() const {
  return mag_used_ ? orientation_9d() : orientation_6d();
}

}  // namespace demtrack::fusion
