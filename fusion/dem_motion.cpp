#include "fusion/dem_motion.hpp"

#include "fusion/dem_derivatives.hpp"

namespace demtrack::dem {

namespace {

Eigen::Quaterniond pure(const Eigen::Vector3d& v) {
  return Eigen::Quaterniond(0.0, v.x(), v.y(), v.z());
}

DualQuat pure(const Twist& xi) { return {pure(xi.ang), pure(xi.lin)}; }

DualQuat scaled(const DualQuat& s, double k) {
  DualQuat r;
  r.real.coeffs() = k * s.real.coeffs();
  r.dual.coeffs() = k * s.dual.coeffs();
  return r;
}

Twist vec_parts(const DualQuat& s) { return {s.real.vec(), s.dual.vec()}; }

}  // namespace

DualQuat rate_from_spatial_twist(const DualQuat& s, const Twist& spatial) {
  return scaled(pure(spatial) * s, 0.5);
}

DualQuat rate_from_body_twist(const DualQuat& s, const Twist& body) {
  return scaled(s * pure(body), 0.5);
}

Twist spatial_twist(const DualQuat& s, const DualQuat& s_dot) {
  return vec_parts(scaled(s_dot * conjugate(s), 2.0));
}

Twist body_twist(const DualQuat& s, const DualQuat& s_dot) {
  return vec_parts(scaled(conjugate(s) * s_dot, 2.0));
}

Dem dem_rates_from_spatial_twist(const Dem& e, const Twist& spatial) {
  assert(e.rot.allFinite() && e.lin.allFinite());
  // J_l⁻¹ = αI + k e eᵀ − ½[e]× (α = c/(2f), k = −g/f) and its derivative
  // along e₂ = u, d(J_l⁻¹)[u] = −½[u]× + 2k′(e·u)(e eᵀ − θ²I) + k([e]×[u]× + [u]×[e]×),
  // applied to vectors directly: no 3×3 matrix is formed (a third of the
  // work). [e]×[u]×ω + [u]×[e]×ω = u(e·ω) + e(u·ω) − 2(e·u)ω.
  const Eigen::Vector3d& r = e.rot;
  const Eigen::Vector3d& u = e.lin;
  const Eigen::Vector3d& w = spatial.ang;
  const Eigen::Vector3d& v = spatial.lin;
  const double theta2 = r.squaredNorm();
  const Scalars s = scalars(theta2);
  const double alpha = 0.5 * s.c / s.f;
  const double k = -s.g / s.f;
  const double dk = (0.5 * s.g * s.g - s.h * s.f) / (s.f * s.f);  // dk/d(θ²)
  const double rw = r.dot(w);
  const double rv = r.dot(v);
  const double ru = r.dot(u);
  const double uw = u.dot(w);
  const Eigen::Vector3d rot_rate = alpha * w + (k * rw) * r - 0.5 * r.cross(w);
  const Eigen::Vector3d lin_rate = alpha * v + (k * rv) * r - 0.5 * r.cross(v) - 0.5 * u.cross(w) +
                                   (2.0 * dk * ru) * (rw * r - theta2 * w) +
                                   k * (rw * u + uw * r - 2.0 * ru * w);
  return {rot_rate, lin_rate};
}

// The body twist of exp(½ê) is the spatial twist of exp(−½ê) = exp(½ê)⁻¹
// with the opposite sign, so J_r(ê) = J_l(−ê) (as 6×6 SE(3) Jacobians).
Dem dem_rates_from_body_twist(const Dem& e, const Twist& body) {
  return dem_rates_from_spatial_twist(-e, body);
}

Twist spatial_twist_from_dem_rates(const Dem& e, const Dem& e_dot) {
  const Eigen::Matrix3d j = left_jacobian(e.rot);
  return {j * e_dot.rot, j * e_dot.lin + d_left_jacobian(e.rot, e.lin) * e_dot.rot};
}

Twist body_twist_from_dem_rates(const Dem& e, const Dem& e_dot) {
  return spatial_twist_from_dem_rates(-e, e_dot);
}

DualQuat sclerp(const DualQuat& a, const DualQuat& b, double tau) {
  assert(std::isfinite(tau));
  const DualQuat bb = a.real.dot(b.real) < 0.0 ? scaled(b, -1.0) : b;
  return a * exp(tau * log(conjugate(a) * bb));
}

DualQuat normalize(const DualQuat& s) {
  const double n2 = s.real.squaredNorm();
  assert(n2 > 0.0);
  if (!(n2 > 0.0)) return DualQuat{};
  const double n = std::sqrt(n2);
  const double pd = s.real.dot(s.dual);
  DualQuat r;
  r.real.coeffs() = s.real.coeffs() / n;
  r.dual.coeffs() = s.dual.coeffs() / n - (pd / (n2 * n)) * s.real.coeffs();
  return r;
}

DualQuat dlb(std::span<const DualQuat> poses, std::span<const double> weights) {
  assert(poses.size() == weights.size() && !poses.empty());
  if (poses.size() != weights.size() || poses.empty()) return DualQuat{};
  DualQuat sum;
  sum.real.coeffs().setZero();
  for (std::size_t i = 0; i < poses.size(); ++i) {
    assert(weights[i] >= 0.0);
    const double w = poses[0].real.dot(poses[i].real) < 0.0 ? -weights[i] : weights[i];
    sum.real.coeffs() += w * poses[i].real.coeffs();
    sum.dual.coeffs() += w * poses[i].dual.coeffs();
  }
  return normalize(sum);
}

DualQuat integrate_spatial_twist(const DualQuat& s, const Twist& spatial, double dt) {
  return exp(Dem{dt * spatial.ang, dt * spatial.lin}) * s;
}

DualQuat integrate_body_twist(const DualQuat& s, const Twist& body, double dt) {
  return s * exp(Dem{dt * body.ang, dt * body.lin});
}

}  // namespace demtrack::dem
