#include "fusion/two_axis_heading.hpp"

#include <cmath>

namespace demtrack::fusion {
namespace {
constexpr double kDegToRad = 3.14159265358979323846 / 180.0;
}  // namespace

TwoAxisHeading::TwoAxisHeading(const Eigen::Vector3d& parent_axis,
                               const Eigen::Vector3d& child_axis, const TwoAxisHeadingParams& p)
    : parent_axis_(parent_axis.normalized()),
      child_axis_(child_axis.normalized()),
      params_(p),
      spread2_(std::pow(p.spread_deg * kDegToRad, 2)),
      noise2_(std::pow(p.noise_deg * kDegToRad, 2)),
      max_violation_(std::sin(p.max_violation_deg * kDegToRad)) {
  p_ << spread2_, 0, 0, std::pow(std::sin(p.axis_offset_deg * kDegToRad), 2);
}

void TwoAxisHeading::forget() {
  p_(0, 0) = spread2_;
  p_(0, 1) = p_(1, 0) = 0.0;
}

double TwoAxisHeading::sigma() const { return std::sqrt(p_(0, 0)); }

void TwoAxisHeading::predict(double dt_s) {
  // Ornstein–Uhlenbeck for δ: the mean decays by a, the variance relaxes
  // to the stationary spread. The axes' offset is a constant of the body.
  const double a = params_.revert_s > 0 ? std::exp(-dt_s / params_.revert_s) : 0.0;
  x_(0) *= a;
  p_.row(0) *= a;
  p_.col(0) *= a;
  p_(0, 0) += (1 - a * a) * spread2_;
}

double TwoAxisHeading::update(std::int64_t t_ns, const Eigen::Quaterniond& parent,
                              const Eigen::Quaterniond& child, double relative_rate) {
  if (!started_) {  // the first frame only starts the clock
    started_ = true;
    t_ns_ = t_ns;
    return x_(0);
  }
  if (t_ns <= t_ns_) return x_(0);
  const double dt = static_cast<double>(t_ns - t_ns_) * 1e-9;
  t_ns_ = t_ns;
  predict(dt);

  const Eigen::Vector3d w1 = parent * parent_axis_;
  const Eigen::Vector3d c = child * child_axis_;
  const double cd = std::cos(x_(0)), sd = std::sin(x_(0));
  const Eigen::Vector3d v(cd * c.x() - sd * c.y(), sd * c.x() + cd * c.y(), c.z());
  const double violation = w1.dot(v) - x_(1);
  const double sensitivity = -w1.x() * v.y() + w1.y() * v.x();  // w1 · (ẑ × v)
  if (!std::isfinite(violation) || !std::isfinite(sensitivity) || !std::isfinite(relative_rate)) {
    return x_(0);
  }
  if (std::abs(sensitivity) < params_.min_sensitivity || std::abs(violation) > max_violation_) {
    return x_(0);
  }
  // violation(δ + e, offset + o) ≈ violation + s e − o = 0.
  const Eigen::RowVector2d h(sensitivity, -1.0);
  const double motion = params_.rate_noise_s * relative_rate;
  const double r = (noise2_ + motion * motion) * params_.correlation_s / dt;
  const Eigen::Vector2d ph = p_ * h.transpose();
  const Eigen::Vector2d k = ph / (h.dot(ph) + r);
  x_ -= k * violation;
  p_ -= k * ph.transpose();
  return x_(0);
}

}  // namespace demtrack::fusion
