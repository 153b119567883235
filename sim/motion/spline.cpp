#include "sim/motion/spline.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <numbers>

#include "fusion/dem.hpp"

namespace demtrack::sim {

CubicSpline::CubicSpline(std::size_t dims, std::vector<double> samples, double dt)
    : dims_(dims), dt_(dt), y_(std::move(samples)), m_(y_.size(), 0.0) {
  assert(dims_ > 0 && dt_ > 0 && !y_.empty() && y_.size() % dims_ == 0);
  const std::size_t n = frames();
  if (n < 3) return;  // one or two samples: the spline is a point or a line
  // M_{k−1} + 4 M_k + M_{k+1} = 6 (y_{k+1} − 2 y_k + y_{k−1}) / dt² for the
  // inner samples, M_0 = M_{n−1} = 0. The matrix is the same for every
  // coordinate: eliminate once (Thomas), then solve every column.
  std::vector<double> c(n, 0.0);  // modified super-diagonal
  for (std::size_t k = 1; k + 1 < n; ++k) c[k] = 1.0 / (4.0 - (k > 1 ? c[k - 1] : 0.0));
  const double s = 6.0 / (dt_ * dt_);
  for (std::size_t d = 0; d < dims_; ++d) {
    const auto y = [&](std::size_t k) { return y_[k * dims_ + d]; };
    double prev = 0;
    for (std::size_t k = 1; k + 1 < n; ++k) {
      const double rhs = s * (y(k + 1) - 2.0 * y(k) + y(k - 1));
      prev = (rhs - (k > 1 ? prev : 0.0)) * c[k];
      m_[k * dims_ + d] = prev;
    }
    for (std::size_t k = n - 2; k >= 2; --k)
      m_[(k - 1) * dims_ + d] -= c[k - 1] * m_[k * dims_ + d];
  }
}

double CubicSpline::duration() const {
  return frames() < 2 ? 0.0 : static_cast<double>(frames() - 1) * dt_;
}

void CubicSpline::eval(double t, std::span<double> out) const {
  assert(out.size() >= dims_);
  const std::size_t n = frames();
  const double x = std::isfinite(t) ? std::clamp(t / dt_, 0.0, static_cast<double>(n - 1)) : 0.0;
  const std::size_t k = std::min(static_cast<std::size_t>(x), n < 2 ? 0 : n - 2);
  const double u = x - static_cast<double>(k);
  if (n < 2) {
    for (std::size_t d = 0; d < dims_; ++d) out[d] = y_[d];
    return;
  }
  const double v = 1.0 - u;
  const double h2 = dt_ * dt_ / 6.0;
  const double a = h2 * (v * v * v - v), b = h2 * (u * u * u - u);
  const double* y0 = &y_[k * dims_];
  const double* m0 = &m_[k * dims_];
  for (std::size_t d = 0; d < dims_; ++d)
    out[d] = v * y0[d] + u * y0[d + dims_] + a * m0[d] + b * m0[d + dims_];
}

Eigen::Vector3d nearest_rotation_vector(const Eigen::Quaterniond& ref, const Eigen::Quaterniond& q,
                                        const Eigen::Vector3d& previous) {
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  const Eigen::Vector3d v = dem::log_rot((ref.conjugate() * q).normalized());
  const double theta = v.norm();
  Eigen::Vector3d axis;
  if (theta > 1e-12) {
    axis = v / theta;
  } else if (previous.norm() > 1e-12) {
    axis = previous.normalized();  // any axis gives identity at 2πn
  } else {
    return v;
  }
  // Along the axis the candidates are axis·(θ + 2πn); the nearest to
  // `previous` has θ + 2πn nearest previous·axis.
  const double along = previous.dot(axis);
  const double n = std::round((along - theta) / kTwoPi);
  return axis * (theta + kTwoPi * n);
}

std::vector<Eigen::Vector3d> rotation_coordinates(std::span<const Eigen::Quaterniond> q,
                                                  const Eigen::Quaterniond& ref) {
  std::vector<Eigen::Vector3d> out;
  out.reserve(q.size());
  Eigen::Vector3d prev = Eigen::Vector3d::Zero();
  for (const Eigen::Quaterniond& r : q) {
    prev = nearest_rotation_vector(ref, r, prev);
    out.push_back(prev);
  }
  return out;
}

}  // namespace demtrack::sim
