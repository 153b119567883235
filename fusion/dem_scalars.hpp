#pragma once
// The four scalar functions of the rotation angle that carry the whole dual
// exponential map (DEM.md, "Four scalar functions carry everything"):
//
//   c(θ) = cos(θ/2)
//   f(θ) = sin(θ/2)/θ
//   g(θ) = (c/2 − f)/θ²          = df/d(θ²) · 2
//   h(θ) = dg/d(θ²)              = −(f/4 + 3g)/(2θ²)
//
// All four are even, entire functions of θ, so they are evaluated from θ²
// and never need θ itself near zero.
//
// Why a series up to θ = 1 rad and not only up to θ ≈ 1e-2 (DEM.md's
// cutoff): the closed forms of g and h subtract two numbers that agree to
// about θ²/24 (g) and θ⁴ (h). Their absolute rounding error is therefore
// ≈ 1e-16/θ² (g) and ≈ 2e-16/θ⁴ (h). DEM.md's cutoff keeps them *finite*,
// but the 8×6 Jacobian multiplies g by e₁·e₂ and h by (e₁·e₂)|e₁|², so with
// |e₂| = 10 the closed forms lose ~1e-13 at θ = 1e-2 and only drop below
// 1e-15 (scaled) from θ ≈ 1. Below θ = 1 the Taylor series of all four
// converge fast (x = θ/2 ≤ 1/2), so eight terms are exact to double
// precision and cost no trigonometric call at all.
#include <array>
#include <cassert>
#include <cmath>

namespace demtrack::dem {

/// c, f, g, h at one angle θ (rad). Dimensionless; g and h have units of
/// rad⁻² and rad⁻⁴ as functions of θ but are plain doubles here.
struct Scalars {
  double theta;  ///< θ = |e₁| ≥ 0 (rad)
  double c;      ///< cos(θ/2)
  double f;      ///< sin(θ/2)/θ, → 1/2 at θ = 0
  double g;      ///< (c/2 − f)/θ², → −1/24 at θ = 0
  double h;      ///< dg/d(θ²) = −(f/4 + 3g)/(2θ²), → 1/960 at θ = 0
};

namespace detail {

/// Below this θ² all four functions come from their Taylor series.
inline constexpr double kSeriesTheta2 = 1.0;
/// Terms kept in each series (in powers of θ²). With θ² < 1 the first
/// omitted term is below 1e-18 relative for all four functions.
inline constexpr int kSeriesTerms = 8;

constexpr double factorial(int n) {
  double r = 1.0;
  for (int i = 2; i <= n; ++i) r *= i;
  return r;
}
constexpr double pow4(int k) {
  double r = 1.0;
  for (int i = 0; i < k; ++i) r *= 4.0;
  return r;
}
constexpr double alternating(int k) { return k % 2 == 0 ? 1.0 : -1.0; }

// Coefficients of θ^{2k}. Numerators and denominators are exact doubles
// for the terms that matter (4^k·(2k+5)! is a power of two times an odd
// integer below 2^53 up to k = 4), so one division rounds each correctly.
// c = Σ (−1)^k θ^{2k} / (4^k (2k)!)
// f = Σ (−1)^k θ^{2k} / (2·4^k (2k+1)!)
// g = Σ (−1)^{k+1} (k+1) θ^{2k} / (4^{k+1} (2k+3)!)
// h = Σ (−1)^k (k+1)(k+2) θ^{2k} / (4^{k+2} (2k+5)!)
constexpr std::array<double, kSeriesTerms> make_c() {
  std::array<double, kSeriesTerms> a{};
  for (int k = 0; k < kSeriesTerms; ++k) a[k] = alternating(k) / (pow4(k) * factorial(2 * k));
  return a;
}
constexpr std::array<double, kSeriesTerms> make_f() {
  std::array<double, kSeriesTerms> a{};
  for (int k = 0; k < kSeriesTerms; ++k)
    a[k] = alternating(k) / (2.0 * pow4(k) * factorial(2 * k + 1));
  return a;
}
constexpr std::array<double, kSeriesTerms> make_g() {
  std::array<double, kSeriesTerms> a{};
  for (int k = 0; k < kSeriesTerms; ++k)
    a[k] = -alternating(k) * (k + 1) / (pow4(k + 1) * factorial(2 * k + 3));
  return a;
}
constexpr std::array<double, kSeriesTerms> make_h() {
  std::array<double, kSeriesTerms> a{};
  for (int k = 0; k < kSeriesTerms; ++k)
    a[k] = alternating(k) * (k + 1) * (k + 2) / (pow4(k + 2) * factorial(2 * k + 5));
  return a;
}
inline constexpr std::array<double, kSeriesTerms> kC = make_c();
inline constexpr std::array<double, kSeriesTerms> kF = make_f();
inline constexpr std::array<double, kSeriesTerms> kG = make_g();
inline constexpr std::array<double, kSeriesTerms> kH = make_h();

/// Σ a[k] x^k by Estrin's scheme: the same rounding quality as Horner for
/// these fast-decaying alternating series, but a dependency chain of depth
/// 4 instead of 8, which matters because c, f, g, h are on every hot path.
inline double poly8(const std::array<double, 8>& a, double x) {
  const double x2 = x * x;
  const double x4 = x2 * x2;
  const double p01 = a[0] + a[1] * x;
  const double p23 = a[2] + a[3] * x;
  const double p45 = a[4] + a[5] * x;
  const double p67 = a[6] + a[7] * x;
  return (p01 + p23 * x2) + (p45 + p67 * x2) * x4;
}

/// g and h from θ², c and f by their closed forms; only accurate for
/// θ² ≥ kSeriesTheta2 (see the file comment).
inline void closed_form_gh(double theta2, double c, double f, double& g, double& h) {
  g = (0.5 * c - f) / theta2;
  h = -(0.25 * f + 3.0 * g) / (2.0 * theta2);
}

}  // namespace detail

/// c, f, g, h at θ² = |e₁|² (rad²). Precondition: theta2 finite and ≥ 0
/// (asserted in debug builds). Accurate to about 1 ulp in c, f and to a
/// few ulp in g, h over the whole range; no trigonometric call for θ < 1.
/// Valid for every θ (the functions are entire), but f vanishes at θ = 2π,
/// where callers dividing by f (J_l⁻¹, log) must have re-charted first.
inline Scalars scalars(double theta2) {
  assert(std::isfinite(theta2) && theta2 >= 0.0);
  Scalars s{};
  s.theta = std::sqrt(theta2);
  if (theta2 < detail::kSeriesTheta2) {
    s.c = detail::poly8(detail::kC, theta2);
    s.f = detail::poly8(detail::kF, theta2);
    s.g = detail::poly8(detail::kG, theta2);
    s.h = detail::poly8(detail::kH, theta2);
  } else {
    const double half = 0.5 * s.theta;
    s.c = std::cos(half);
    s.f = std::sin(half) / s.theta;
    detail::closed_form_gh(theta2, s.c, s.f, s.g, s.h);
  }
  return s;
}

/// The same functions when θ, cos(θ/2) and sin(θ/2) are already known (as
/// in log, where they come from the quaternion): no trigonometric call at
/// all. Preconditions: theta ≥ 0 finite, c = cos(θ/2), s = sin(θ/2).
inline Scalars scalars_from_half_angle(double theta, double c, double s) {
  assert(std::isfinite(theta) && theta >= 0.0);
  Scalars r{};
  r.theta = theta;
  const double theta2 = theta * theta;
  if (theta2 < detail::kSeriesTheta2) {
    r.c = c;
    r.f = detail::poly8(detail::kF, theta2);
    r.g = detail::poly8(detail::kG, theta2);
    r.h = detail::poly8(detail::kH, theta2);
  } else {
    r.c = c;
    r.f = s / theta;
    detail::closed_form_gh(theta2, r.c, r.f, r.g, r.h);
  }
  return r;
}

}  // namespace demtrack::dem
