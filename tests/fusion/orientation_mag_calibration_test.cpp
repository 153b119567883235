// Magnetometer hard/soft-iron fit: readings m = S·Rᵀ·B + b + noise over
// many orientations give back b (and, with soft iron, a correction that
// puts the readings back on a sphere); orientations about one axis only,
// too few readings and a disturbance are refused with their reason.
#include "fusion/orientation_mag_calibration.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>

namespace demtrack::fusion {
namespace {

const Eigen::Vector3d kEarthField(0.0, 20.0, -40.0);  // µT, ENU: north and down
const Eigen::Vector3d kHardIron(3.0, -2.0, 1.5);      // µT, sensor frame

Eigen::Quaterniond random_orientation(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized();
}

// `count` readings of a sensor in random orientations (sensor → ENU).
MagSphereFit readings(std::uint32_t seed, int count, const Eigen::Matrix3d& soft,
                      double noise = 0.1) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, noise);
  MagSphereFit fit;
  for (int i = 0; i < count; ++i) {
    const Eigen::Quaterniond q = random_orientation(rng);
    const Eigen::Vector3d m =
        soft * (q.conjugate() * kEarthField) + kHardIron + Eigen::Vector3d(n(rng), n(rng), n(rng));
    fit.add(m);
  }
  return fit;
}

TEST(MagSphereFit, RecoversTheHardIronOffsetAndTheFieldStrength) {
  const MagSphereFit fit = readings(11, 600, Eigen::Matrix3d::Identity());
  std::string error;
  const auto s = fit.fit({}, &error);
  ASSERT_TRUE(s) << error;
  EXPECT_LE((s->offset - kHardIron).norm(), 0.05);
  EXPECT_NEAR(s->radius, kEarthField.norm(), 0.05);
  EXPECT_LE(s->offset_sigma, 0.05);
  EXPECT_NEAR(s->rms_residual, 0.1, 0.05);  // the noise along the radius
  EXPECT_EQ(s->used, 600U);
  // A sphere: the correction is (close to) the identity.
  EXPECT_LE((s->correction - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 0.01);
}

TEST(MagSphereFit, SoftIronIsCorrectedBackOntoASphere) {
  Eigen::Matrix3d soft;
  soft << 1.04, 0.02, -0.01, 0.02, 0.97, 0.015, -0.01, 0.015, 1.01;  // symmetric
  const MagSphereFit fit = readings(12, 1500, soft, 0.05);
  std::string error;
  const auto s = fit.fit({}, &error);
  ASSERT_TRUE(s) << error;
  EXPECT_TRUE(s->ellipsoid);
  EXPECT_LE((s->offset - kHardIron).norm(), 0.05);
  // Corrected readings have one length in every orientation.
  std::mt19937 rng(99);
  double worst = 0;
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d m =
        soft * (random_orientation(rng).conjugate() * kEarthField) + kHardIron;
    worst = std::max(worst, std::abs((s->correction * (m - s->offset)).norm() - s->radius));
  }
  EXPECT_LE(worst, 0.1);
  // Uncorrected, the same readings spread by several µT: too much for a
  // sphere to be trusted, unless the residual limit is raised.
  MagSphereOptions o;
  o.ellipsoid = false;
  EXPECT_FALSE(fit.fit(o, &error));
  EXPECT_EQ(error, "the readings do not lie on a sphere");
  o.max_rms_fraction = 0.05;
  const auto sphere_only = fit.fit(o, &error);
  ASSERT_TRUE(sphere_only) << error;
  EXPECT_FALSE(sphere_only->ellipsoid);
  EXPECT_GT(sphere_only->rms_residual, 4 * s->rms_residual);
}

TEST(MagSphereFit, OutliersFromADisturbanceAreLeftOut) {
  MagSphereFit fit = readings(13, 600, Eigen::Matrix3d::Identity());
  for (int i = 0; i < 10; ++i) fit.add(Eigen::Vector3d(100.0 + 3 * i, 0.0, 0.0));  // a tool nearby
  std::string error;
  const auto s = fit.fit({}, &error);
  ASSERT_TRUE(s) << error;
  EXPECT_EQ(s->used, 600U);
  EXPECT_LE((s->offset - kHardIron).norm(), 0.1);
}

// A tool near the sensor for a fifth of the rotations, its field (fixed in
// the world) added to the earth's: least squares alone is pulled off and
// refuses the fit; the robust restart finds the sphere of the others.
TEST(MagSphereFit, ALongDisturbanceIsOutvotedByTheRobustRestart) {
  std::mt19937 rng(21);
  std::normal_distribution<double> n(0.0, 0.1);
  MagSphereFit fit;
  const Eigen::Vector3d tool(12.0, -9.0, 6.0);  // µT, ENU
  for (int i = 0; i < 800; ++i) {
    const Eigen::Quaterniond q = random_orientation(rng);
    const bool near = i >= 300 && i < 460;
    const Eigen::Vector3d world = kEarthField + (near ? tool : Eigen::Vector3d::Zero());
    fit.add(q.conjugate() * world + kHardIron + Eigen::Vector3d(n(rng), n(rng), n(rng)));
  }
  MagSphereOptions plain;
  plain.robust_trials = 0;
  std::string error;
  EXPECT_FALSE(fit.fit(plain, &error));
  EXPECT_EQ(error, "the readings do not lie on a sphere");
  const auto s = fit.fit({}, &error);
  ASSERT_TRUE(s) << error;
  EXPECT_TRUE(s->robust);
  EXPECT_LE((s->offset - kHardIron).norm(), 0.1);
  EXPECT_NEAR(s->radius, kEarthField.norm(), 0.1);
  EXPECT_LE(s->used, 640U);  // the disturbed readings are left out
  // Deterministic: the same readings give the same fit.
  const auto again = fit.fit({}, &error);
  ASSERT_TRUE(again);
  EXPECT_EQ(again->offset, s->offset);
}

TEST(MagSphereFit, RotationAboutOneAxisDoesNotDetermineTheOffset) {
  MagSphereFit fit;
  std::mt19937 rng(14);
  std::normal_distribution<double> n(0.0, 0.1);
  for (int i = 0; i < 600; ++i) {
    const Eigen::Quaterniond q(Eigen::AngleAxisd(0.01 * i, Eigen::Vector3d::UnitZ()));
    fit.add(q.conjugate() * kEarthField + kHardIron + Eigen::Vector3d(n(rng), n(rng), n(rng)));
  }
  std::string error;
  EXPECT_FALSE(fit.fit({}, &error));
  EXPECT_EQ(error, "the orientations do not span the sphere");
}

TEST(MagSphereFit, TooFewAndNonFiniteReadingsAreRefusedAndCounted) {
  MagSphereFit fit = readings(15, 150, Eigen::Matrix3d::Identity());
  fit.add(Eigen::Vector3d(std::nan(""), 0.0, 0.0));
  fit.add(Eigen::Vector3d(0.0, INFINITY, 0.0));
  EXPECT_EQ(fit.samples(), 150U);
  EXPECT_EQ(fit.rejected(), 2U);
  std::string error;
  EXPECT_FALSE(fit.fit({}, &error));
  EXPECT_EQ(error, "too few readings");
  fit.clear();
  EXPECT_EQ(fit.samples(), 0U);
  EXPECT_EQ(fit.rejected(), 0U);
}

TEST(MagSphereFit, ReadingsOffAnySphereAreNotTrusted) {
  // Half the readings in a second field of another strength (the trainee
  // walked next to a steel cabinet for half the step).
  MagSphereFit fit = readings(16, 400, Eigen::Matrix3d::Identity());
  std::mt19937 rng(17);
  for (int i = 0; i < 400; ++i)
    fit.add(random_orientation(rng).conjugate() * (1.5 * kEarthField) + kHardIron);
  MagSphereOptions o;
  o.min_outlier = 50.0;       // nothing may be left out: the fit must see both
  o.max_offset_sigma = 10.0;  // the residual is the check under test
  std::string error;
  EXPECT_FALSE(fit.fit(o, &error));
  EXPECT_EQ(error, "the readings do not lie on a sphere");
}

// Orientations within 70° of one (a limb swung and turned, not a sensor
// turned over in the hand) and general soft iron of 1–3 %: the sphere fit
// leaves residuals above the noise and its centre 1.2–1.5 µT off, while
// its sigma, which counts that residual as noise, says 0.08. The
// ellipsoid's sigma (0.46–0.55) is above max_offset_sigma but its offset
// is much closer: with the soft iron seen, it is used.
TEST(MagSphereFit, SoftIronSeenInTheResidualPrefersTheEllipsoid) {
  Eigen::Matrix3d soft;
  soft << 1.03, 0.02, -0.015, -0.01, 0.98, 0.02, 0.025, -0.01, 1.0;
  constexpr double kMaxAngle = 70.0 * 3.14159265358979323846 / 180.0;
  double sum_sphere = 0, sum_fit = 0;
  for (std::uint32_t seed = 1; seed <= 6; ++seed) {
    std::mt19937 rng(seed);
    std::normal_distribution<double> noise(0.0, 0.25);
    std::normal_distribution<double> n(0.0, 1.0);
    std::uniform_real_distribution<double> angle(0.0, kMaxAngle);
    MagSphereFit fit;
    for (int i = 0; i < 900; ++i) {
      const Eigen::Vector3d axis = Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
      const Eigen::Quaterniond q(Eigen::AngleAxisd(angle(rng), axis));
      fit.add(soft * (q.conjugate() * kEarthField) + kHardIron +
              Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
    }
    std::string error;
    MagSphereOptions sphere_only;
    sphere_only.soft_iron_sigma_factor = 1.0;  // the ellipsoid at max_offset_sigma only
    const auto sphere = fit.fit(sphere_only, &error);
    ASSERT_TRUE(sphere) << error;
    ASSERT_FALSE(sphere->ellipsoid) << seed;
    EXPECT_GT((sphere->offset - kHardIron).norm(), 5 * sphere->offset_sigma) << seed;
    const auto s = fit.fit({}, &error);
    ASSERT_TRUE(s) << error;
    EXPECT_TRUE(s->ellipsoid) << seed;
    EXPECT_GT(s->offset_sigma, MagSphereOptions{}.max_offset_sigma) << seed;
    sum_sphere += (sphere->offset - kHardIron).norm();
    sum_fit += (s->offset - kHardIron).norm();
  }
  std::printf("  mean offset error: sphere %.2f uT, with the ellipsoid %.2f uT\n", sum_sphere / 6,
              sum_fit / 6);
  EXPECT_LT(sum_fit, 0.5 * sum_sphere);
}

}  // namespace
}  // namespace demtrack::fusion
