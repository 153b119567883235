#pragma once
// DEM core: the value types, the maps between DEM coordinates and unit
// dual quaternions, the group operations, the charts, and the Jacobians on
// the hot path. Everything is inline so -O2 reaches DEM.md's speed targets.
// Include "fusion/dem.hpp" rather than this header.
//
// Conventions (DEM.md): quaternions are unit, Hamilton product, Eigen
// storage (x, y, z, w). A pose σ = q + ε d maps points from the child
// (body) frame to the parent (reference) frame: p_parent = R(q) p_child + t,
// with d = ½ t ⊗ q. Angles in rad, lengths in m (any consistent length unit
// works: every length output has the unit of e₂ / t).
//
// Non-finite input is the caller's bug: it is asserted in debug builds and
// propagates (never crashes) in release builds.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cassert>
#include <cmath>

#include "fusion/dem_scalars.hpp"

namespace demtrack::dem {

/// A DEM value ê = e₁ + ε e₂: the se(3) twist whose exponential is a pose.
/// Also used for DEM parameter rates ė = ė₁ + ε ė₂ (rad/s, m/s).
struct Dem {
  /// e₁: rotation vector, axis × angle (rad), θ = |e₁|.
  Eigen::Vector3d rot = Eigen::Vector3d::Zero();
  /// e₂: linear part of the twist (m), Sophus' υ. NOT the translation:
  /// t = J_l(e₁) e₂.
  Eigen::Vector3d lin = Eigen::Vector3d::Zero();
};

/// A dual quaternion σ = q + ε d. As a pose: unit q (rotation child →
/// parent) and d = ½ t ⊗ q (t: child origin in the parent frame, m).
struct DualQuat {
  Eigen::Quaterniond real = Eigen::Quaterniond::Identity();
  Eigen::Quaterniond dual = Eigen::Quaterniond(0.0, 0.0, 0.0, 0.0);
};

// ---- Dem arithmetic (componentwise on both parts; valid in one chart) ----

inline Dem operator+(const Dem& a, const Dem& b) { return {a.rot + b.rot, a.lin + b.lin}; }
inline Dem operator-(const Dem& a, const Dem& b) { return {a.rot - b.rot, a.lin - b.lin}; }
inline Dem operator-(const Dem& a) { return {-a.rot, -a.lin}; }
inline Dem operator*(double s, const Dem& a) { return {s * a.rot, s * a.lin}; }
inline Dem operator*(const Dem& a, double s) { return {s * a.rot, s * a.lin}; }

/// [v]×: the matrix with [v]× w = v × w.
inline Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return m;
}

// ---- Rotation: the exponential map (EM) ----

/// q(e) = (f e, c): the unit quaternion rotating by |e| rad about e/|e|
/// (maps vectors from the rotated (child) frame to the reference frame).
/// theta receives |e| (rad). Precondition: e finite.
inline Eigen::Quaterniond exp_rot_and_theta(const Eigen::Vector3d& e, double& theta) {
  assert(e.allFinite());
  const Scalars s = scalars(e.squaredNorm());
  theta = s.theta;
  return Eigen::Quaterniond(s.c, s.f * e.x(), s.f * e.y(), s.f * e.z());
}

/// q(e) = (f e, c); see exp_rot_and_theta. e: rotation vector (rad).
inline Eigen::Quaterniond exp_rot(const Eigen::Vector3d& e) {
  double theta = 0;
  return exp_rot_and_theta(e, theta);
}

namespace detail {
/// θ/|v| for the quaternion (v, w) with w ≥ 0, so that log = (θ/|v|) v.
/// atan2 is scale invariant, so a slightly unnormalised q still gives the
/// angle of q/|q|.
inline double log_scale(double s2, double w, double& theta) {
  // atan(x)/x = Σ (−x²)ⁿ/(2n+1), x = |v|/w = tan(θ/2): with x² < 1e-2
  // (θ < 11.4°, most joint and per-sample rotations) the first omitted
  // term (x²⁰/21) is below 1e-21, and ten multiply-adds cost far less
  // than atan2.
  // Evaluated by Estrin's scheme (dependency depth 5 instead of Horner's
  // 10) with one division: this runs for every finger rate of every frame.
  if (s2 < 1e-2 * w * w) {
    const double inv_w = 1.0 / w;
    const double y = -s2 * inv_w * inv_w;  // −x²
    const double y2 = y * y;
    const double y4 = y2 * y2;
    const double p0 = 1.0 + (1.0 / 3.0) * y;
    const double p1 = 1.0 / 5.0 + (1.0 / 7.0) * y;
    const double p2 = 1.0 / 9.0 + (1.0 / 11.0) * y;
    const double p3 = 1.0 / 13.0 + (1.0 / 15.0) * y;
    const double p4 = 1.0 / 17.0 + (1.0 / 19.0) * y;
    const double r = (p0 + p1 * y2) + ((p2 + p3 * y2) + p4 * y4) * y4;
    const double scale = 2.0 * r * inv_w;
    theta = scale * std::sqrt(s2);
    return scale;
  }
  const double s = std::sqrt(s2);
  theta = 2.0 * std::atan2(s, w);
  return theta / s;
}
}  // namespace detail

/// log(q): the rotation vector e (rad) with q(e) = ±q and θ = |e| ≤ π.
/// q is flipped to w ≥ 0 first. theta receives |e|. Precondition: q unit
/// (scale does not change the result), finite.
inline Eigen::Vector3d log_rot_and_theta(const Eigen::Quaterniond& q, double& theta) {
  assert(q.coeffs().allFinite());
  const double sign = q.w() < 0.0 ? -1.0 : 1.0;
  const double w = sign * q.w();
  const Eigen::Vector3d v = sign * q.vec();
  const double scale = detail::log_scale(v.squaredNorm(), w, theta);
  return scale * v;
}

/// log(q); see log_rot_and_theta.
inline Eigen::Vector3d log_rot(const Eigen::Quaterniond& q) {
  double theta = 0;
  return log_rot_and_theta(q, theta);
}

/// SO(3) left Jacobian J_l(e) = I + A E + B E², E = [e]×, A = 2f²,
/// B = 2cg + f², written as 2cf I + A E + B e eᵀ (no cancellation).
/// Maps parameter rates to spatial angular velocity: ω = J_l(e) ė.
/// Also t = J_l(e₁) e₂. e: rotation vector (rad), any θ.
inline Eigen::Matrix3d left_jacobian(const Eigen::Vector3d& e) {
  assert(e.allFinite());
  const Scalars s = scalars(e.squaredNorm());
  const double a = 2.0 * s.f * s.f;
  const double b = 2.0 * s.c * s.g + s.f * s.f;
  Eigen::Matrix3d j = b * e * e.transpose();
  j.diagonal().array() += 2.0 * s.c * s.f;
  j += a * skew(e);
  return j;
}

/// J_l(e)⁻¹ = I − ½E + k E², k = −g/f, written as (c/(2f)) I − ½E + k e eᵀ.
/// Maps spatial angular velocity to parameter rates: ė = J_l⁻¹(e) ω.
/// Precondition: θ < 2π (f ≠ 0); stays well conditioned for θ ≤ π, so
/// re-chart with reparameterize first. This form takes s = scalars(e.squaredNorm())
/// (bit-identical to the one below; for callers that need the scalars for more).
inline Eigen::Matrix3d left_jacobian_inv(const Scalars& s, const Eigen::Vector3d& e) {
  const double k = -s.g / s.f;
  Eigen::Matrix3d j = k * e * e.transpose();
  j.diagonal().array() += 0.5 * s.c / s.f;
  j -= 0.5 * skew(e);
  return j;
}
/// J_l(e)⁻¹; see above. e: rotation vector (rad).
inline Eigen::Matrix3d left_jacobian_inv(const Eigen::Vector3d& e) {
  assert(e.allFinite());
  return left_jacobian_inv(scalars(e.squaredNorm()), e);
}

/// dq/de (4×3, rows x, y, z, w of q; columns e): [f I + g e eᵀ ; −½ f eᵀ].
/// e: rotation vector (rad). Tends to ½[I ; −eᵀ/2] at θ = 0.
inline Eigen::Matrix<double, 4, 3> dq_de(const Eigen::Vector3d& e) {
  assert(e.allFinite());
  const Scalars s = scalars(e.squaredNorm());
  Eigen::Matrix<double, 4, 3> j;
  j.topRows<3>() = s.g * e * e.transpose();
  j.topRows<3>().diagonal().array() += s.f;
  j.row(3) = -0.5 * s.f * e.transpose();
  return j;
}

// ---- The dual map ----

/// exp(½ ê) = q(e₁) + ε (dq/de)(e₁) e₂: the pose whose SE(3) matrix is the
/// matrix exponential of the twist (υ = e₂, ω = e₁). theta receives |e₁|.
/// d = (f e₂ + g (e₁·e₂) e₁, −½ f (e₁·e₂)). Precondition: e finite.
/// Accuracy ≤ 1e-15·max(1, |e₂|) absolute at every θ; for θ > π prefer
/// exp(reparameterize(e)): near θ = 2π the pose is near the identity and
/// only the re-charted form keeps t relatively accurate.
inline DualQuat exp_and_theta(const Dem& e, double& theta) {
  assert(e.rot.allFinite() && e.lin.allFinite());
  const Scalars s = scalars(e.rot.squaredNorm());
  theta = s.theta;
  const double eu = e.rot.dot(e.lin);
  DualQuat r;
  r.real = Eigen::Quaterniond(s.c, s.f * e.rot.x(), s.f * e.rot.y(), s.f * e.rot.z());
  const Eigen::Vector3d dv = s.f * e.lin + (s.g * eu) * e.rot;
  r.dual = Eigen::Quaterniond(-0.5 * s.f * eu, dv.x(), dv.y(), dv.z());
  return r;
}

/// exp(½ ê); see exp_and_theta.
inline DualQuat exp(const Dem& e) {
  double theta = 0;
  return exp_and_theta(e, theta);
}

/// Translation of a Dem without building σ: t = J_l(e₁) e₂ =
/// 2cf e₂ + A (e₁ × e₂) + B (e₁·e₂) e₁ (m, parent frame).
inline Eigen::Vector3d translation(const Dem& e) {
  assert(e.rot.allFinite() && e.lin.allFinite());
  const Scalars s = scalars(e.rot.squaredNorm());
  const double a = 2.0 * s.f * s.f;
  const double b = 2.0 * s.c * s.g + s.f * s.f;
  return (2.0 * s.c * s.f) * e.lin + a * e.rot.cross(e.lin) + (b * e.rot.dot(e.lin)) * e.rot;
}

/// t = 2 vec(d ⊗ q*) (m): the child origin in the parent frame. Precondition:
/// σ a unit dual quaternion.
inline Eigen::Vector3d translation(const DualQuat& s) {
  const Eigen::Quaterniond& q = s.real;
  const Eigen::Quaterniond& d = s.dual;
  return 2.0 * (q.w() * d.vec() - d.w() * q.vec() + q.vec().cross(d.vec()));
}

/// log(σ): the Dem with θ = |e₁| ≤ π and exp(log σ) = ±σ. σ is flipped to
/// q_w ≥ 0 first; e₁ = log(q), e₂ = J_l⁻¹(e₁) t. theta receives |e₁|.
/// Pure translation (e₁ = 0) needs no branch. Precondition: σ a unit dual
/// quaternion (q unit, q·d = 0), finite.
inline Dem log_and_theta(const DualQuat& sigma, double& theta) {
  assert(sigma.real.coeffs().allFinite() && sigma.dual.coeffs().allFinite());
  const double sign = sigma.real.w() < 0.0 ? -1.0 : 1.0;
  const double w = sign * sigma.real.w();
  const Eigen::Vector3d v = sign * sigma.real.vec();
  const double s2 = v.squaredNorm();
  const double scale = detail::log_scale(s2, w, theta);
  Dem e;
  e.rot = scale * v;
  // For a unit q, scale = θ/sin(θ/2) = 1/f and c = w, so J_l⁻¹ =
  // (c/(2f)) I − ½E − (g/f) e eᵀ needs only g: no trigonometry, no division
  // by f (series below θ = 1 as in scalars(), closed form above).
  const double theta2 = theta * theta;
  const double g = theta2 < detail::kSeriesTheta2 ? detail::poly8(detail::kG, theta2)
                                                  : (0.5 * w - 1.0 / scale) / theta2;
  const Eigen::Vector3d t = translation(sigma);  // sign-free: t(−σ) = t(σ)
  e.lin = (0.5 * w * scale) * t - 0.5 * e.rot.cross(t) + (-g * scale * e.rot.dot(t)) * e.rot;
  return e;
}

/// log(σ); see log_and_theta.
inline Dem log(const DualQuat& sigma) {
  double theta = 0;
  return log_and_theta(sigma, theta);
}

// ---- Group operations on unit dual quaternions ----

/// Dual quaternion product a ⊗ b = q_a q_b + ε (q_a d_b + d_a q_b): the pose
/// "b expressed in a's child frame, then a" (T_a · T_b).
inline DualQuat operator*(const DualQuat& a, const DualQuat& b) {
  DualQuat r;
  r.real = a.real * b.real;
  r.dual.coeffs() = (a.real * b.dual).coeffs() + (a.dual * b.real).coeffs();
  return r;
}

/// Quaternion conjugate of both parts, q* + ε d*. For a unit dual
/// quaternion this is the inverse pose (parent → child).
inline DualQuat conjugate(const DualQuat& s) { return {s.real.conjugate(), s.dual.conjugate()}; }

/// Inverse pose (maps parent-frame points to the child frame). Precondition:
/// σ unit; then σ⁻¹ = σ*.
inline DualQuat inverse(const DualQuat& s) { return conjugate(s); }

/// The pose from a rotation q (child → parent, unit) and a translation t
/// (m, parent frame): σ = q + ε ½ t ⊗ q.
inline DualQuat from_rotation_translation(const Eigen::Quaterniond& q, const Eigen::Vector3d& t) {
  DualQuat r;
  r.real = q;
  r.dual.coeffs() = 0.5 * (Eigen::Quaterniond(0.0, t.x(), t.y(), t.z()) * q).coeffs();
  return r;
}

/// Applies the pose to a point: p_parent = R(q) p_child + t (m).
inline Eigen::Vector3d act(const DualQuat& s, const Eigen::Vector3d& p) {
  return s.real * p + translation(s);
}

/// The homogeneous 4×4 transform [[R, t], [0, 1]] (child → parent).
inline Eigen::Matrix4d to_matrix(const DualQuat& s) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = s.real.toRotationMatrix();
  m.topRightCorner<3, 1>() = translation(s);
  return m;
}

/// The same transform straight from DEM coordinates.
inline Eigen::Matrix4d to_matrix(const Dem& e) { return to_matrix(exp(e)); }

// ---- Charts: the dynamic reparameterization (DEM.md, paper eq. 4) ----

namespace detail {
// 2π split in two doubles (Cody–Waite), so θ − 2πn keeps full precision.
inline constexpr double kTwoPiHi = 6.283185307179586232e+00;
inline constexpr double kTwoPiLo = 2.449293598294706414e-16;
inline constexpr double kPi = 3.141592653589793116e+00;
inline constexpr double kPiLo = 1.224646799147353207e-16;  // π − kPi

/// An unevaluated sum hi + lo with |lo| ≤ ulp(hi)/2.
struct TwoDouble {
  double hi, lo;
};

/// a·b to about twice double precision (the compensated "Dot2" of Ogita,
/// Rump and Oishi, 2005): each product's rounding error is recovered
/// exactly with an fma, each sum's with TwoSum. Used where the result is
/// much smaller than |a||b|, or feeds a cancellation, and must stay
/// relatively accurate.
inline TwoDouble dot_compensated(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  double sum = 0.0;
  double err = 0.0;
  for (int i = 0; i < 3; ++i) {
    const double p = a(i) * b(i);
    const double p_err = std::fma(a(i), b(i), -p);
    const double t = sum + p;
    const double z = t - sum;
    err += ((sum - (t - z)) + (p - z)) + p_err;
    sum = t;
  }
  const double hi = sum + err;
  return {hi, err - (hi - sum)};
}

/// |a| to about twice double precision: √(hi + lo) by one Newton step on
/// the double square root, with the residual hi − r² taken exactly by fma.
inline TwoDouble norm_compensated(const Eigen::Vector3d& a) {
  const TwoDouble n2 = dot_compensated(a, a);
  const double r = std::sqrt(n2.hi);
  if (r == 0.0) return {0.0, 0.0};
  const double lo = (std::fma(-r, r, n2.hi) + n2.lo) / (2.0 * r);
  const double hi = r + lo;
  return {hi, lo - (hi - r)};
}
}  // namespace detail

/// The equivalent chart with θ' = |e₁'| ≤ π. For θ ≤ π returns e unchanged.
/// Otherwise removes n = round(θ/2π) turns, e₁' = (1 − 2πn/θ) e₁, and
/// changes e₂ by the derivative of that map:
///   e₂' = (1 − 2πn/θ) e₂ + (2πn/θ³)(e₁·e₂) e₁,
/// so exp(e') = (−1)ⁿ exp(e) (same pose). sign_flipped (if not null)
/// receives whether n is odd. Precondition: e finite, θ ≲ 1e6 rad.
/// Accuracy: the new chart is exact to a few ulp, and t = J_l(e₁')e₂' keeps
/// 2e-15 relative accuracy even where |t| ≪ |e₂| (θ → 2π), which exp(e)
/// evaluated in the old chart cannot (it is only accurate relative to |e₂|).
inline Dem reparameterize_and_sign(const Dem& e, bool* sign_flipped) {
  assert(e.rot.allFinite() && e.lin.allFinite());
  const double theta2 = e.rot.squaredNorm();
  if (sign_flipped != nullptr) *sign_flipped = false;
  // Clearly inside the chart: no need for the exact angle.
  if (theta2 < detail::kPi * detail::kPi * (1.0 - 1e-12)) return e;
  // θ and θ − 2πn to about twice double precision: θ' ≪ θ near θ = 2π, so
  // a plain |e₁| (rounded to ulp(2π) ≈ 9e-16) would make θ' and with it the
  // new chart relatively inaccurate exactly where the pose is close to the
  // identity and |t| ≪ |e₂|.
  const detail::TwoDouble theta = detail::norm_compensated(e.rot);
  // θ ≤ π compared in two-double precision, so the decision agrees with the
  // exact angle even within an ulp of π.
  if (theta.hi < detail::kPi || (theta.hi == detail::kPi && theta.lo <= detail::kPiLo)) return e;
  // n = round(θ/2π) with halves rounded up (θ just above π must give 1);
  // θ' = θ − 2πn is the reduced (signed) angle, |θ'| ≤ π.
  const double n = std::floor(theta.hi / detail::kTwoPiHi + 0.5);
  const double reduced =
      std::fma(-n, detail::kTwoPiHi, theta.hi) + (theta.lo - n * detail::kTwoPiLo);
  const double scale = reduced / theta.hi;
  const double two_pi_n = n * detail::kTwoPiHi + n * detail::kTwoPiLo;
  Dem r;
  r.rot = scale * e.rot;
  // Near θ = 2π the translation J_l(e₁)e₂ can be far smaller than e₂, and
  // its axial part comes from e₁·e₂ here: a plain dot product's rounding
  // (ulp(|e₁||e₂|)) would then be a large relative error in t.
  const detail::TwoDouble eu = detail::dot_compensated(e.rot, e.lin);
  r.lin = scale * e.lin + (two_pi_n / (theta2 * theta.hi) * (eu.hi + eu.lo)) * e.rot;
  if (sign_flipped != nullptr) *sign_flipped = std::fmod(n, 2.0) != 0.0;
  return r;
}

/// The equivalent chart with θ ≤ π; see reparameterize_and_sign.
inline Dem reparameterize(const Dem& e) { return reparameterize_and_sign(e, nullptr); }

// ---- The full Jacobian of the dual map ----

/// DJ_q[u] (4×3): the derivative of (dq/de)(e) u with respect to e,
///   [ g(e·u) I + 2h(e·u) e eᵀ + g(u eᵀ + e uᵀ) ; −½ g(e·u) eᵀ − ½ f uᵀ ].
/// Given the scalars of e (saves recomputing them).
inline Eigen::Matrix<double, 4, 3> d_dq_de(const Scalars& s, const Eigen::Vector3d& e,
                                           const Eigen::Vector3d& u) {
  const double eu = e.dot(u);
  Eigen::Matrix<double, 4, 3> j;
  j.topRows<3>() =
      (2.0 * s.h * eu) * e * e.transpose() + s.g * (u * e.transpose() + e * u.transpose());
  j.topRows<3>().diagonal().array() += s.g * eu;
  j.row(3) = (-0.5 * s.g * eu) * e.transpose() - (0.5 * s.f) * u.transpose();
  return j;
}

/// The 8×6 Jacobian J_sigma_e of σ = exp(½ê) (rows: q x,y,z,w then d
/// x,y,z,w; columns: e₁ then e₂): [[J_q, 0], [DJ_q[e₂], J_q]].
inline Eigen::Matrix<double, 8, 6> jacobian(const Dem& e) {
  assert(e.rot.allFinite() && e.lin.allFinite());
  const Scalars s = scalars(e.rot.squaredNorm());
  Eigen::Matrix<double, 4, 3> jq;
  jq.topRows<3>() = s.g * e.rot * e.rot.transpose();
  jq.topRows<3>().diagonal().array() += s.f;
  jq.row(3) = -0.5 * s.f * e.rot.transpose();
  Eigen::Matrix<double, 8, 6> j;
  j.topLeftCorner<4, 3>() = jq;
  j.topRightCorner<4, 3>().setZero();
  j.bottomLeftCorner<4, 3>() = d_dq_de(s, e.rot, e.lin);
  j.bottomRightCorner<4, 3>() = jq;
  return j;
}

}  // namespace demtrack::dem
