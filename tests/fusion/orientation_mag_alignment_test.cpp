// The soft iron's rotation part from gravity: corrected fields turned by a
// small rotation in the sensor frame, with the vertical per reading, give
// the rotation back; orientations that leave it free are refused; and
// through MagSphereFit general (non-symmetric) soft iron ends with the
// corrected field pointing where the true one does.
#include "fusion/orientation_mag_alignment.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>
#include <string>

#include "fusion/orientation_mag_calibration.hpp"

namespace demtrack::fusion {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;
const Eigen::Vector3d kEarthField(0.0, 19.5, -44.0);  // µT, ENU
const Eigen::Vector3d kUp = Eigen::Vector3d::UnitZ();

Eigen::Quaterniond random_orientation(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized();
}

// A small rotation error about a fixed, oblique axis.
Eigen::Matrix3d rotation_error(double deg) {
  return Eigen::AngleAxisd(deg * kDeg, Eigen::Vector3d(1.0, -2.0, 0.5).normalized())
      .toRotationMatrix();
}

struct Readings {
  std::vector<Eigen::Vector3d> fields, up;
  std::vector<bool> keep;
};

// Fields seen turned by `r` in random orientations, the vertical tilted by
// `tilt_noise_deg` (the filter's inclination error) and the field by
// `noise` µT.
Readings turned(std::uint32_t seed, int count, const Eigen::Matrix3d& r, double noise,
                double tilt_noise_deg) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  Readings out;
  for (int i = 0; i < count; ++i) {
    const Eigen::Quaterniond q = random_orientation(rng);  // sensor → ENU
    const Eigen::Vector3d e(n(rng), n(rng), n(rng));
    out.fields.push_back(r * (q.conjugate() * kEarthField) + noise * e);
    const Eigen::Vector3d tilt_axis(n(rng), n(rng), 0.0);
    const Eigen::Quaterniond tilt(
        Eigen::AngleAxisd(tilt_noise_deg * kDeg * n(rng), tilt_axis.normalized()));
    out.up.push_back((q.conjugate() * (tilt * kUp)).normalized());
    out.keep.push_back(true);
  }
  return out;
}

TEST(MagAlignment, RecoversTheRotationOfTheCorrectedField) {
  const Eigen::Matrix3d r = rotation_error(2.0);
  const Readings x = turned(1, 600, r, 0.0, 0.0);
  std::string error;
  const auto a = align_to_gravity(x.fields, x.up, x.keep, {}, &error);
  ASSERT_TRUE(a) << error;
  // A undoes r: A·r is the identity.
  EXPECT_LT(Eigen::AngleAxisd(a->rotation * r).angle(), 1e-6);
  EXPECT_NEAR(a->angle_rad, 2.0 * kDeg, 1e-6);
  EXPECT_GT(a->dip_rms_before_rad, 0.5 * kDeg);
  EXPECT_LT(a->dip_rms_after_rad, 1e-6);
}

TEST(MagAlignment, SensorNoiseAndTiltErrorsLeaveATenthOfADegree) {
  const Eigen::Matrix3d r = rotation_error(2.0);
  // 0.25 µT per axis (the simulated sensors' noise), vertical off by 0.5°.
  const Readings x = turned(2, 900, r, 0.25, 0.5);
  std::string error;
  const auto a = align_to_gravity(x.fields, x.up, x.keep, {}, &error);
  ASSERT_TRUE(a) << error;
  EXPECT_LT(Eigen::AngleAxisd(a->rotation * r).angle(), 0.1 * kDeg);
  EXPECT_LT(a->sigma_rad, 0.1 * kDeg);
  EXPECT_LT(a->dip_rms_after_rad, a->dip_rms_before_rad);
}

TEST(MagAlignment, KeptReadingsOnly) {
  const Eigen::Matrix3d r = rotation_error(1.5);
  Readings x = turned(3, 600, r, 0.0, 0.0);
  // A disturbance on readings the sphere fit left out.
  for (std::size_t i = 0; i < 100; ++i) {
    x.fields[i] += Eigen::Vector3d(15.0, 0.0, 0.0);
    x.keep[i] = false;
  }
  std::string error;
  const auto a = align_to_gravity(x.fields, x.up, x.keep, {}, &error);
  ASSERT_TRUE(a) << error;
  EXPECT_LT(Eigen::AngleAxisd(a->rotation * r).angle(), 1e-6);
}

TEST(MagAlignment, TurningAboutTheVerticalAloneIsRefused) {
  // The sensor only turns about the vertical: u is one direction in the
  // sensor frame, and a rotation about it changes no dip.
  std::mt19937 rng(4);
  std::normal_distribution<double> n(0.0, 0.25);
  Readings x;
  const Eigen::Matrix3d r = rotation_error(2.0);
  for (int i = 0; i < 600; ++i) {
    const Eigen::Quaterniond q(Eigen::AngleAxisd(0.01 * i, kUp));
    x.fields.push_back(r * (q.conjugate() * kEarthField) + Eigen::Vector3d(n(rng), n(rng), n(rng)));
    x.up.push_back(q.conjugate() * kUp);
    x.keep.push_back(true);
  }
  std::string error;
  EXPECT_FALSE(align_to_gravity(x.fields, x.up, x.keep, {}, &error));
  EXPECT_EQ(error, "the orientations do not determine it");
}

TEST(MagAlignment, TooFewOrUnusableReadingsAreRefused) {
  const Readings x = turned(5, 150, Eigen::Matrix3d::Identity(), 0.1, 0.0);
  std::string error;
  EXPECT_FALSE(align_to_gravity(x.fields, x.up, x.keep, {}, &error));
  EXPECT_EQ(error, "too few readings");
  Readings y = turned(6, 300, Eigen::Matrix3d::Identity(), 0.1, 0.0);
  for (std::size_t i = 0; i < 200; ++i) y.up[i] = Eigen::Vector3d(std::nan(""), 0.0, 0.0);
  EXPECT_FALSE(align_to_gravity(y.fields, y.up, y.keep, {}, &error));
  EXPECT_EQ(error, "too few readings");
}

TEST(MagAlignment, AnImplausiblyLargeRotationIsRefused) {
  const Readings x = turned(7, 600, rotation_error(15.0), 0.0, 0.0);
  std::string error;
  EXPECT_FALSE(align_to_gravity(x.fields, x.up, x.keep, {}, &error));
  EXPECT_EQ(error, "the rotation is implausibly large");
  MagAlignmentOptions wide;
  wide.max_angle_rad = 20.0 * kDeg;
  EXPECT_TRUE(align_to_gravity(x.fields, x.up, x.keep, wide, &error)) << error;
}

// General soft iron (its antisymmetric part turns the field by ~1.5°) and
// hard iron, readings with the vertical: the ellipsoid fit alone leaves
// the corrected field turned; with the alignment it points where the true
// field does.
TEST(MagAlignment, MagSphereFitWithTheVerticalRemovesTheSoftIronRotation) {
  Eigen::Matrix3d soft;
  soft << 1.02, 0.03, -0.01, -0.02, 0.99, 0.015, 0.025, -0.01, 1.0;
  const Eigen::Vector3d hard(2.0, -1.0, 1.5);
  std::mt19937 rng(8);
  std::normal_distribution<double> n(0.0, 0.1);
  MagSphereFit with_up, without_up;
  std::vector<Eigen::Quaterniond> orientations;
  for (int i = 0; i < 1200; ++i) {
    const Eigen::Quaterniond q = random_orientation(rng);
    const Eigen::Vector3d m =
        soft * (q.conjugate() * kEarthField) + hard + Eigen::Vector3d(n(rng), n(rng), n(rng));
    with_up.add(m, q.conjugate() * kUp);
    without_up.add(m);
    orientations.push_back(q);
  }
  std::string error;
  const auto aligned = with_up.fit({}, &error);
  ASSERT_TRUE(aligned) << error;
  ASSERT_TRUE(aligned->ellipsoid);
  ASSERT_TRUE(aligned->alignment) << aligned->alignment_error;
  const auto plain = without_up.fit({}, &error);
  ASSERT_TRUE(plain) << error;
  EXPECT_FALSE(plain->alignment);
  EXPECT_EQ(plain->alignment_error, "no vertical with the readings");
  // The worst angle between corrected and true field over the readings.
  const auto worst = [&](const MagSphere& s) {
    double w = 0;
    for (const auto& q : orientations) {
      const Eigen::Vector3d truth = q.conjugate() * kEarthField;
      const Eigen::Vector3d c = s.correction * (soft * truth + hard - s.offset);
      w = std::max(w, std::acos(std::clamp(c.normalized().dot(truth.normalized()), -1.0, 1.0)));
    }
    return w;
  };
  EXPECT_GT(worst(*plain), 1.0 * kDeg);
  EXPECT_LT(worst(*aligned), 0.1 * kDeg);
}

}  // namespace
}  // namespace demtrack::fusion
