// Velocities, interpolation and integration in DEM terms.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <random>

#include "fusion/dem.hpp"
#include "tests/fusion/dem_test_util.hpp"

namespace demtrack::dem {
namespace {

using test::pose_distance;
using test::random_vec;
using test::rng;
double twist_distance(const Twist& a, const Twist& b) {
  return std::max((a.ang - b.ang).cwiseAbs().maxCoeff(), (a.lin - b.lin).cwiseAbs().maxCoeff());
}
DualQuat fd_rate(const DualQuat& a, const DualQuat& b, double h) {
  DualQuat r;
  r.real.coeffs() = (b.real.coeffs() - a.real.coeffs()) / h;
  r.dual.coeffs() = (b.dual.coeffs() - a.dual.coeffs()) / h;
  return r;
}

TEST(DemTwist, RateAndTwistRoundTripAndFrameChange) {
  rng().seed(40508);  // each test alone gives the same inputs as in the full run
  for (int i = 0; i < 50; ++i) {
    const DualQuat s = exp(Dem{random_vec(0.06 * i), random_vec(2.0)});
    const Twist xi{random_vec(1.5), random_vec(0.7)};
    EXPECT_LE(twist_distance(spatial_twist(s, rate_from_spatial_twist(s, xi)), xi), 1e-15);
    EXPECT_LE(twist_distance(body_twist(s, rate_from_body_twist(s, xi)), xi), 1e-15);
    // Body twist of the same motion: ω_b = Rᵀω, v_b = Rᵀṫ = Rᵀ(v + ω × t).
    const Twist b = body_twist(s, rate_from_spatial_twist(s, xi));
    const Eigen::Matrix3d rt = s.real.toRotationMatrix().transpose();
    const Eigen::Vector3d t = translation(s);
    EXPECT_LE((b.ang - rt * xi.ang).norm(), 1e-14);
    EXPECT_LE((b.lin - rt * (xi.lin + xi.ang.cross(t))).norm(), 1e-14);
  }
}

// Along a straight DEM trajectory e(t) = e + t ė, the twist from the DEM
// rates must match the finite-difference twist of exp(e(t)), and the rates
// recovered from that twist must be ė.
TEST(DemRates, AgreeWithFiniteDifferencesOfExpAlongATrajectory) {
  rng().seed(35533);  // each test alone gives the same inputs as in the full run
  const double h = 1e-6;
  for (int i = 0; i < 60; ++i) {
    const Dem e{random_vec(0.05 * i), random_vec(1.0 + i % 4)};  // θ up to ~3
    const Dem ed{random_vec(0.8), random_vec(0.5)};
    const DualQuat sm = exp(e - h * ed), sp = exp(e + h * ed), s0 = exp(e);
    DualQuat sdot;
    sdot.real.coeffs() = (sp.real.coeffs() - sm.real.coeffs()) / (2 * h);
    sdot.dual.coeffs() = (sp.dual.coeffs() - sm.dual.coeffs()) / (2 * h);
    const Twist spatial = spatial_twist(s0, sdot), body = body_twist(s0, sdot);
    EXPECT_LE(twist_distance(spatial_twist_from_dem_rates(e, ed), spatial), 1e-8) << i;
    EXPECT_LE(twist_distance(body_twist_from_dem_rates(e, ed), body), 1e-8) << i;
    const Dem r = dem_rates_from_spatial_twist(e, spatial);
    const Dem rb = dem_rates_from_body_twist(e, body);
    EXPECT_LE(std::max((r.rot - ed.rot).norm(), (r.lin - ed.lin).norm()), 1e-8) << i;
    EXPECT_LE(std::max((rb.rot - ed.rot).norm(), (rb.lin - ed.lin).norm()), 1e-8) << i;
    // Exact inverses of each other (no differences involved).
    const Dem back = dem_rates_from_spatial_twist(e, spatial_twist_from_dem_rates(e, ed));
    EXPECT_LE(std::max((back.rot - ed.rot).norm(), (back.lin - ed.lin).norm()), 1e-13);
  }
}

// dem_rates_from_spatial_twist applies J_l⁻¹ and its derivative to
// vectors without forming them: it must equal the matrix definitions
// (left_jacobian_inv, d_left_jacobian_inv) from the identity through the
// series region of the scalars to angles near π.
TEST(DemRates, VectorFormMatchesTheJacobianMatrices) {
  rng().seed(90411);  // each test alone gives the same inputs as in the full run
  const double angles[] = {0.0, 1e-9, 1e-5, 1e-3, 0.05, 0.3, 1.0, 2.0, 3.0, 3.1};
  for (const double angle : angles) {
    for (int i = 0; i < 20; ++i) {
      Eigen::Vector3d rot = random_vec(1.0);
      rot = rot.norm() > 0 ? Eigen::Vector3d(rot.normalized() * angle) : rot;
      const Dem e{rot, random_vec(1.5)};
      const Twist spatial{random_vec(2.0), random_vec(1.0)};
      const Dem got = dem_rates_from_spatial_twist(e, spatial);
      const Eigen::Matrix3d jinv = left_jacobian_inv(e.rot);
      const Eigen::Vector3d want_rot = jinv * spatial.ang;
      const Eigen::Vector3d want_lin =
          jinv * spatial.lin + d_left_jacobian_inv(e.rot, e.lin) * spatial.ang;
      const double scale = 1.0 + want_rot.norm() + want_lin.norm();
      EXPECT_LE((got.rot - want_rot).norm(), 1e-12 * scale) << "angle " << angle << " i " << i;
      EXPECT_LE((got.lin - want_lin).norm(), 1e-12 * scale) << "angle " << angle << " i " << i;
    }
  }
}

TEST(DemSclerp, HitsBothEndsAndHasConstantTwist) {
  rng().seed(16751);  // each test alone gives the same inputs as in the full run
  for (int i = 0; i < 40; ++i) {
    const DualQuat a = exp(Dem{random_vec(0.07 * i), random_vec(1.0)});
    DualQuat b = exp(Dem{random_vec(3.0 - 0.07 * i), random_vec(2.0)});
    if (i % 2)
      b = DualQuat{Eigen::Quaterniond(-b.real.coeffs()), Eigen::Quaterniond(-b.dual.coeffs())};
    EXPECT_LE(pose_distance(sclerp(a, b, 0.0), a), 1e-15);
    EXPECT_LE(pose_distance(sclerp(a, b, 1.0), b), 2e-15);
    // Body twist along τ, by differences, is the same everywhere and equals
    // the log of the relative pose (short way round).
    const double h = 1e-6;
    Twist first;
    for (int k = 0; k <= 4; ++k) {
      const double tau = 0.05 + 0.2 * k;
      const DualQuat s0 = sclerp(a, b, tau - h), s1 = sclerp(a, b, tau + h);
      const Twist tw = body_twist(sclerp(a, b, tau), fd_rate(s0, s1, 2 * h));
      if (k == 0) first = tw;
      EXPECT_LE(twist_distance(tw, first), 1e-8) << "tau=" << tau;
    }
    const Dem rel = log(conjugate(a) * b);
    EXPECT_LE(twist_distance(first, Twist{rel.rot, rel.lin}), 1e-8);
    EXPECT_LE(rel.rot.norm(), M_PI);
  }
}

TEST(DemDlb, OneInputAndUnitResult) {
  rng().seed(13807);  // each test alone gives the same inputs as in the full run
  for (int i = 0; i < 30; ++i) {
    const DualQuat a = exp(Dem{random_vec(0.1 * i), random_vec(1.0)});
    const std::array<DualQuat, 1> one{a};
    const std::array<double, 1> w1{0.7};
    EXPECT_LE(pose_distance(dlb(one, w1), a), 3e-16);
    // A pose and its negative are the same pose: hemisphere alignment.
    const DualQuat na{Eigen::Quaterniond(-a.real.coeffs()), Eigen::Quaterniond(-a.dual.coeffs())};
    const std::array<DualQuat, 2> two{a, na};
    const std::array<double, 2> w2{0.5, 0.5};
    EXPECT_LE(pose_distance(dlb(two, w2), a), 3e-16);
    const std::array<double, 2> w10{1.0, 0.0};
    const DualQuat b = exp(Dem{random_vec(1.0), random_vec(1.0)});
    const std::array<DualQuat, 2> ab{a, b};
    EXPECT_LE(pose_distance(dlb(ab, w10), a), 3e-16);
    const DualQuat m = dlb(ab, w2);
    EXPECT_NEAR(m.real.norm(), 1.0, 1e-15);
    EXPECT_NEAR(m.real.dot(m.dual), 0.0, 1e-15);
    // Blending a small motion: DLB of two nearby poses is close to ScLERP.
    const DualQuat c = a * exp(Dem{random_vec(0.01), random_vec(0.01)});
    const std::array<DualQuat, 2> ac{a, c};
    EXPECT_LE(pose_distance(dlb(ac, w2), sclerp(a, c, 0.5)), 1e-5);
  }
  // normalize() makes any non-zero p + εd unit.
  DualQuat raw{Eigen::Quaterniond(2.0, 0.1, -0.3, 0.5), Eigen::Quaterniond(0.4, 0.2, 0.1, -0.7)};
  const DualQuat n = normalize(raw);
  EXPECT_NEAR(n.real.norm(), 1.0, 1e-15);
  EXPECT_NEAR(n.real.dot(n.dual), 0.0, 1e-15);
}

TEST(DemIntegrate, ConstantTwistIsExactExp) {
  rng().seed(77159);  // each test alone gives the same inputs as in the full run
  for (int i = 0; i < 30; ++i) {
    const DualQuat s0 = exp(Dem{random_vec(0.1 * i), random_vec(1.0)});
    const Twist xi{random_vec(2.0), random_vec(1.0)};
    const double dt = 0.01;
    EXPECT_LE(pose_distance(integrate_spatial_twist(DualQuat{}, xi, dt),
                            exp(Dem{dt * xi.ang, dt * xi.lin})),
              0.0);
    // 100 steps of dt = one step of 100 dt (exp(n ξ) = exp(ξ)ⁿ).
    DualQuat s = s0, sb = s0;
    for (int k = 0; k < 100; ++k) {
      s = integrate_spatial_twist(s, xi, dt);
      sb = integrate_body_twist(sb, xi, dt);
    }
    EXPECT_LE(pose_distance(s, integrate_spatial_twist(s0, xi, 100 * dt)), 1e-13);
    EXPECT_LE(pose_distance(sb, integrate_body_twist(s0, xi, 100 * dt)), 1e-13);
    // And the spatial twist of that motion is ξ.
    const double h = 1e-6;
    const Twist tw = spatial_twist(s0, fd_rate(integrate_spatial_twist(s0, xi, -h),
                                               integrate_spatial_twist(s0, xi, h), 2 * h));
    EXPECT_LE(twist_distance(tw, xi), 1e-8);
  }
}

// ξ(t) = a(t) ξ₀ commutes with itself, so σ(T) = exp(A(T) ξ₀) σ₀ with
// A = ∫a exactly; RK4 in DEM coordinates must converge to it at order 4,
// through re-charts (θ passes π several times).
TEST(DemIntegrate, Rk4InDemCoordinatesConvergesWithOrderFour) {
  rng().seed(19695);  // each test alone gives the same inputs as in the full run
  const Dem e0{Eigen::Vector3d(0.8, -1.9, 1.2), Eigen::Vector3d(0.3, 0.5, -0.2)};
  const Twist xi0{Eigen::Vector3d(1.1, 0.9, -2.2), Eigen::Vector3d(0.4, -0.6, 0.8)};
  auto a = [](double t) { return 1.0 + 0.5 * std::sin(3.0 * t); };
  auto big_a = [](double t) { return t + (1.0 - std::cos(3.0 * t)) / 6.0; };
  const double T = 5.0;
  const DualQuat exact = exp(Dem{big_a(T) * xi0.ang, big_a(T) * xi0.lin}) * exp(e0);
  auto field = [&](double t) { return Twist{a(t) * xi0.ang, a(t) * xi0.lin}; };
  int recharts = 0;
  // Count re-charts on the coarsest run: θ before re-charting > π.
  {
    Dem e = e0;
    for (int i = 0; i < 50; ++i) {
      const Dem next = integrate_rk4_spatial(e, i * T / 50, T / 50, 1, field);
      recharts += (next.rot - e.rot).norm() > 1.0;
      e = next;
    }
  }
  EXPECT_GE(recharts, 2);
  std::array<double, 4> err{};
  for (int level = 0; level < 4; ++level) {
    const int steps = 50 << level;
    const Dem e = integrate_rk4_spatial(e0, 0.0, T / steps, steps, field);
    EXPECT_LE(e.rot.norm(), M_PI + 1e-12);
    err[level] = pose_distance(exp(e), exact);
  }
  std::printf("  RK4 pose errors for 50,100,200,400 steps: %.3e %.3e %.3e %.3e\n", err[0], err[1],
              err[2], err[3]);
  for (int level = 0; level < 3; ++level) {
    const double order = std::log2(err[level] / err[level + 1]);
    EXPECT_GT(order, 3.6) << "level " << level;
    EXPECT_LT(order, 4.4) << "level " << level;
  }
  EXPECT_LT(err[3], 1e-7);
}

}  // namespace
}  // namespace demtrack::dem
