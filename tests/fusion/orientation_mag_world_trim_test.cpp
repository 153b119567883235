// The world-frame trim of a hard-iron calibration: readings turned into
// the world by their 6D orientation must be one field; a tool brought
// near for seconds is not, whatever the orientations, and is left out
// before the sphere is fitted.
#include "fusion/orientation_mag_world_trim.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "fusion/orientation_mag_calibration.hpp"

namespace demtrack::fusion {
namespace {

const Eigen::Vector3d kEarthField(0.0, 20.0, -40.0);  // µT, ENU
const Eigen::Vector3d kHardIron(3.0, -2.0, 1.5);      // µT, sensor frame
constexpr double kNoise = 0.25;                       // µT per axis

struct Session {
  std::vector<Eigen::Vector3d> m;     // readings, sensor frame
  std::vector<Eigen::Quaterniond> q;  // 6D orientation, sensor → 6D world
  std::vector<double> disturbance;    // |transient field| at each reading, µT
};

// A tool brought near and taken away: sin²-shaped over `count` readings
// from `first`, `peak` µT at most, along `direction` (world frame).
struct Tool {
  int first = 0, count = 0;
  double peak = 0;
  Eigen::Vector3d direction = kEarthField.normalized();
};

// A sensor turned smoothly through many orientations for 10 s at 100 Hz.
// Its 6D world is ENU turned by 40° about the vertical, and turns on by
// 1.5° over the session (gyro bias); `tools` disturb it.
Session turning_sensor(const std::vector<Tool>& tools, std::uint32_t seed, double noise) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, noise);
  Session s;
  const int count = 1000;
  for (int i = 0; i < count; ++i) {
    const double t = 0.01 * i;
    const Eigen::Quaterniond truth =
        Eigen::AngleAxisd(1.3 * t, Eigen::Vector3d::UnitZ()) *
        Eigen::AngleAxisd(1.1 * std::sin(0.9 * t), Eigen::Vector3d::UnitX()) *
        Eigen::AngleAxisd(1.4 * std::sin(0.55 * t + 1.0), Eigen::Vector3d::UnitY());
    Eigen::Vector3d tool = Eigen::Vector3d::Zero();
    for (const Tool& k : tools) {
      const double x = (i - k.first) / static_cast<double>(k.count);
      const double bump = x > 0 && x < 1 ? std::pow(std::sin(std::numbers::pi * x), 2) : 0.0;
      tool += k.peak * bump * k.direction;
    }
    s.m.push_back(truth.conjugate() * (kEarthField + tool) + kHardIron +
                  Eigen::Vector3d(n(rng), n(rng), n(rng)));
    const double heading = 0.7 + 0.026 * t / 10.0;
    s.q.push_back(Eigen::AngleAxisd(heading, Eigen::Vector3d::UnitZ()) * truth);
    s.disturbance.push_back(tool.norm());
  }
  return s;
}

// One tool along the earth field's direction (off the sphere, not along
// it) over readings 300–600.
Session turning_sensor(double peak, std::uint32_t seed = 5, double noise = kNoise) {
  return turning_sensor({{300, 300, peak}}, seed, noise);
}

TEST(MagWorldTrim, FindsTheHardIronAndLeavesOutTheTransientField) {
  const Session s = turning_sensor(12.0);
  const auto trim = trim_to_world_field(s.m, s.q);
  ASSERT_TRUE(trim);
  EXPECT_LE((trim->offset - kHardIron).norm(), 0.3);
  EXPECT_NEAR(trim->field.norm(), kEarthField.norm(), 0.3);
  std::size_t disturbed_kept = 0, clean_dropped = 0, clean = 0;
  for (std::size_t i = 0; i < s.m.size(); ++i) {
    if (s.disturbance[i] > 3.0 && trim->keep[i]) ++disturbed_kept;
    if (s.disturbance[i] == 0.0) {
      ++clean;
      if (!trim->keep[i]) ++clean_dropped;
    }
  }
  EXPECT_EQ(disturbed_kept, 0U);
  EXPECT_LE(clean_dropped, clean / 50);  // noise alone keeps 98 % or more
  // What is kept is the sensor noise (the trim cuts its tail a little).
  EXPECT_NEAR(trim->rms_residual, kNoise, 0.03);
  // Deterministic.
  const auto again = trim_to_world_field(s.m, s.q);
  ASSERT_TRUE(again);
  EXPECT_EQ(again->offset, trim->offset);
  EXPECT_EQ(again->keep, trim->keep);
}

// An Xsens reports the field normalized to the earth's (|B| ≈ 1): the
// sphere fit's own radial trim (its floor in reading units) then leaves
// nothing out, and only the world trim separates the transient; having
// left readings out, its own fit is the result.
TEST(MagWorldTrim, NormalizedReadingsAreFittedOnlyWithTheWorldTrim) {
  const Session s = turning_sensor(12.0);
  const double unit = kEarthField.norm();
  MagSphereFit fit;
  for (std::size_t i = 0; i < s.m.size(); ++i) fit.add(s.m[i] / unit, s.q[i]);
  MagSphereOptions sphere;
  sphere.ellipsoid = false;
  std::string error;
  const auto trimmed = fit.fit(sphere, &error);
  ASSERT_TRUE(trimmed) << error;
  EXPECT_TRUE(trimmed->world);
  EXPECT_LE((trimmed->offset * unit - kHardIron).norm(), 0.3);
  EXPECT_LE(trimmed->used, 800U);  // the transient's readings are out
  // The figures are the world fit's, not the failed sphere's.
  EXPECT_NEAR(trimmed->rms_residual * unit, kNoise, 0.03);
  EXPECT_GT(trimmed->offset_sigma, 0.0);
  EXPECT_LE(trimmed->offset_sigma * unit, 0.1);
  EXPECT_FALSE(trimmed->ellipsoid);
  sphere.world_trim = false;
  EXPECT_FALSE(fit.fit(sphere, &error));
  EXPECT_EQ(error, "the readings do not lie on a sphere");
}

// Most of the session disturbed: a weak tool drifting in and out over
// the first 3.5 s (4 µT at most, across the field) and a strong one over
// 5–7.5 s (30 µT). The weak one's readings are bent into a fit of single
// readings by the model's unknowns; fits through stretches of time, scored
// on the least 35 % of residuals, keep to the clean 40 %.
TEST(MagWorldTrim, ATransientOverMostOfTheSessionIsLeftOut) {
  const Eigen::Vector3d across = kEarthField.unitOrthogonal();
  const Session s = turning_sensor({{-50, 400, 4.0, across}, {500, 250, 30.0}}, 7, kNoise);
  const auto trim = trim_to_world_field(s.m, s.q);
  ASSERT_TRUE(trim);
  EXPECT_LE((trim->offset - kHardIron).norm(), 0.3);
  EXPECT_NEAR(trim->rms_residual, kNoise, 0.05);
  std::size_t disturbed_kept = 0;
  for (std::size_t i = 0; i < s.m.size(); ++i)
    if (s.disturbance[i] > 2.0 && trim->keep[i]) ++disturbed_kept;
  EXPECT_EQ(disturbed_kept, 0U);
}

TEST(MagWorldTrim, WithoutADisturbanceNearlyEverythingIsKept) {
  const Session s = turning_sensor(0.0, 9);
  const auto trim = trim_to_world_field(s.m, s.q);
  ASSERT_TRUE(trim);
  EXPECT_GE(trim->kept, 980U);
  EXPECT_LE((trim->offset - kHardIron).norm(), 0.1);
  // The standard error says how far the offset is: 1000 readings of
  // 0.25 µT noise pin it to a few hundredths, and the error is within a
  // few of them.
  EXPECT_GT(trim->offset_sigma, 0.005);
  EXPECT_LT(trim->offset_sigma, 0.05);
  EXPECT_LE((trim->offset - kHardIron).norm(), 4.0 * trim->offset_sigma);
}

// Readings far noisier than a magnetometer calibration may leave (1 µT
// per axis, 2.2 % of the field) fail the sphere's residual test; the
// world fit, having left the transient out, must pass the same test on
// its own residual, and does not.
TEST(MagWorldTrim, AWorldFitIsJudgedByItsOwnResidual) {
  const Session s = turning_sensor(12.0, 5, 1.0);
  MagSphereFit fit;
  for (std::size_t i = 0; i < s.m.size(); ++i) fit.add(s.m[i], s.q[i]);
  MagSphereOptions o;
  o.ellipsoid = false;
  std::string error;
  EXPECT_FALSE(fit.fit(o, &error));
  EXPECT_EQ(error, "the readings do not agree with one field in the world frame");
  // Allowed that residual, the world fit is the result, with its figures.
  o.max_rms_fraction = 0.03;
  const auto loose = fit.fit(o, &error);
  ASSERT_TRUE(loose) << error;
  EXPECT_TRUE(loose->world);
  const auto world = trim_to_world_field(s.m, s.q);
  ASSERT_TRUE(world);
  EXPECT_GT(world->rms_residual, 0.015 * world->field.norm());
  EXPECT_EQ(loose->rms_residual, world->rms_residual);
  EXPECT_EQ(loose->offset_sigma, world->offset_sigma);
  EXPECT_EQ(loose->used, world->kept);
}

TEST(MagWorldTrim, OrientationsThatDoNotTurnOrMismatchedInputsGiveNothing) {
  std::vector<Eigen::Vector3d> m(200, kEarthField + kHardIron);
  std::vector<Eigen::Quaterniond> q(200, Eigen::Quaterniond::Identity());
  EXPECT_FALSE(trim_to_world_field(m, q));
  q.pop_back();
  EXPECT_FALSE(trim_to_world_field(m, q));
}

}  // namespace
}  // namespace demtrack::fusion
