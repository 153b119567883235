// The glove calibration's response curve between the captured poses: a
// bend sensor's smooth response is followed by the parabola through the
// open, grip and fist knots (no kink, so no jump in the gain and in the
// finger's rate at the grip pose), and a parabola that would fold falls
// back to the piecewise-linear curve; a pose the converter clipped is
// left out of it. The angle noise (analytic gains)
// against numeric differences of the whole mapping.
#include <gtest/gtest.h>

#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>

#include "fusion/glove_calibration.hpp"

namespace demtrack::fusion {
namespace {

GloveSample reading(double index_near) {
  GloveSample s;
  s.device_id = "glove";
  s.set(GloveSensor::index_near, 0, index_near);
  return s;
}

double index_mcp(const GloveCalibration& c, double v) {
  return c.angles(reading(v)).fingers[0].mcp_flexion;
}

// Calibrated from index_near values at the open, grip and fist poses.
GloveCalibration calibrated(double open, double grip, double fist) {
  GloveCalibration c;
  c.capture(HandCalibrationPose::open, reading(open));
  c.capture(HandCalibrationPose::grip, reading(grip));
  c.capture(HandCalibrationPose::fist, reading(fist));
  EXPECT_FALSE(c.fit().has_value());
  return c;
}

double reference_mcp(HandCalibrationPose p) { return reference_hand(p).fingers[0].mcp_flexion; }

TEST(GloveCalibration, ThePosesMapOntoTheirReferenceAngles) {
  const GloveCalibration c = calibrated(0.1, 0.5, 0.7);
  EXPECT_NEAR(index_mcp(c, 0.1), reference_mcp(HandCalibrationPose::open), 1e-12);
  EXPECT_NEAR(index_mcp(c, 0.5), reference_mcp(HandCalibrationPose::grip), 1e-12);
  EXPECT_NEAR(index_mcp(c, 0.7), reference_mcp(HandCalibrationPose::fist), 1e-12);
}

TEST(GloveCalibration, TheGainHasNoJumpAtTheGripPose) {
  // Open → grip is 1 rad over 0.4, grip → fist 0.35 rad over 0.2: chords
  // of 2.5 and 1.75 rad per unit. A kinked curve's gain jumps by 0.75 at
  // the grip value; the parabola's changes smoothly.
  const GloveCalibration c = calibrated(0.1, 0.5, 0.7);
  const double e = 1e-4;
  const double below = (index_mcp(c, 0.5) - index_mcp(c, 0.5 - e)) / e;
  const double above = (index_mcp(c, 0.5 + e) - index_mcp(c, 0.5)) / e;
  EXPECT_NEAR(below, above, 0.01);
  // Between the knots it bends like the parabola through them.
  const double x0 = 0.1, x1 = 0.5, x2 = 0.7;
  const double s01 = 1.0 / 0.4, s12 = 0.35 / 0.2, k = (s12 - s01) / (x2 - x0);
  for (const double v : {0.2, 0.3, 0.45, 0.6, 0.65}) {
    EXPECT_NEAR(index_mcp(c, v), s01 * (v - x0) + k * (v - x0) * (v - x1), 1e-12) << v;
  }
  // Past the ends: on along the parabola's end slopes.
  const double slope2 = s01 + k * (2 * x2 - x0 - x1);
  EXPECT_NEAR(index_mcp(c, 0.8), 1.35 + 0.1 * slope2, 1e-12);
  const double slope0 = s01 + k * (x0 - x1);
  EXPECT_NEAR(index_mcp(c, 0.0), -0.1 * slope0, 1e-12);
}

TEST(GloveCalibration, AParabolaThatWouldFoldIsNotUsed) {
  // Grip just past open, fist far on: the parabola through them turns
  // back before the fist value. The curve stays the increasing chords.
  const GloveCalibration c = calibrated(0.1, 0.2, 0.7);
  EXPECT_NEAR(index_mcp(c, 0.15), 0.5, 1e-12);
  EXPECT_NEAR(index_mcp(c, 0.45), 1.0 + 0.35 * 0.5, 1e-12);
  double last = index_mcp(c, 0.0);
  for (int i = 1; i <= 100; ++i) {
    const double now = index_mcp(c, 0.01 * i);
    EXPECT_GT(now, last) << 0.01 * i;
    last = now;
  }
}

TEST(GloveCalibration, AFistReadAtTheConvertersTopIsLeftOutOfTheCurve) {
  // A sensor whose fist reading the 12-bit converter clipped (4095 of
  // 4096): the fist's angle lies beyond that reading. The curve is the
  // open-grip chord run on to the rail (which reaches the fist's angle
  // well before it), so a reading between grip and the rail reads the
  // bend the chord gives, not one squeezed towards the fist's angle.
  constexpr double kTop = 4095.0 / 4096.0;
  const GloveCalibration clipped = calibrated(0.1, 0.5, kTop);
  const double chord = 1.0 / 0.4;  // open → grip: 1 rad over 0.4
  for (const double v : {0.6, 0.8, 0.9, kTop})
    EXPECT_NEAR(index_mcp(clipped, v), chord * (v - 0.1), 1e-12) << v;
  // A grip already near the rail leaves too much bend unread there (the
  // chord ends 0.29 rad short of the fist): the clipped fist stays a knot,
  // so a fist read at the rail reads as the fist.
  const GloveCalibration near = calibrated(0.1, 0.95, kTop);
  EXPECT_NEAR(index_mcp(near, kTop), reference_mcp(HandCalibrationPose::fist), 1e-12);
  EXPECT_NEAR(index_mcp(near, 0.95), reference_mcp(HandCalibrationPose::grip), 1e-12);
  // Just below the clip margin the fist is a knot as before.
  const GloveCalibration kept = calibrated(0.1, 0.5, kTop - 20.0 / 4096.0);
  EXPECT_NEAR(index_mcp(kept, kTop - 20.0 / 4096.0), reference_mcp(HandCalibrationPose::fist),
              1e-12);
  // With open and a clipped fist only, the clipped knot stays: a curve.
  GloveCalibration two;
  two.capture(HandCalibrationPose::open, reading(0.1));
  two.capture(HandCalibrationPose::fist, reading(kTop));
  ASSERT_FALSE(two.fit().has_value());
  EXPECT_NEAR(index_mcp(two, kTop), reference_mcp(HandCalibrationPose::fist), 1e-12);
}

TEST(GloveCalibration, AnglesNoiseIsTheSensorsThroughTheLocalGain) {
  // Open 0.1, grip 0.5, fist 0.55 (the parabola would fold: the chords):
  // 1 rad over 0.4 from open to grip, 0.35 rad over 0.05 from grip to fist,
  // so a count of noise moves the angle 2.8× as far near the fist.
  const GloveCalibration c = calibrated(0.1, 0.5, 0.55);
  constexpr double kNoise = 0.002;
  constexpr std::size_t kIndexMcp = 4;  // after the thumb's four angles
  for (const double v : {0.2, 0.3, 0.52, 0.54}) {
    const double gain = (index_mcp(c, v + 1e-6) - index_mcp(c, v - 1e-6)) / 2e-6;
    EXPECT_NEAR(c.angle_noise(reading(v), kNoise)[kIndexMcp], kNoise * gain, 1e-6) << v;
  }
  EXPECT_NEAR(c.angle_noise(reading(0.54), kNoise)[kIndexMcp], kNoise * 0.35 / 0.05, 1e-6);
  EXPECT_NEAR(c.angle_noise(reading(0.2), kNoise)[kIndexMcp], kNoise * 1.0 / 0.4, 1e-6);
  // PIP follows MCP on a glove without the far sensor: the same noise;
  // the little finger's angles come from no sensor here: none.
  EXPECT_NEAR(c.angle_noise(reading(0.3), kNoise)[kIndexMcp + 1],
              c.angle_noise(reading(0.3), kNoise)[kIndexMcp], 1e-9);
  EXPECT_EQ(c.angle_noise(reading(0.3), kNoise)[16], 0.0);
}

// A full glove whose sensors each read their own angle plus a tenth of
// their neighbour's (the bend that couples in), at the four poses.
GloveSample full_glove(const anat::HandAngles& hand) {
  const anat::HandAngles open = reference_hand(HandCalibrationPose::open);
  GloveSample s;
  s.device_id = "glove";
  for (std::size_t i = 0; i <= static_cast<std::size_t>(GloveSensor::thumb_palm); ++i) {
    const auto sensor = static_cast<GloveSensor>(i);
    const auto moved = [&](GloveSensor which) {
      return *sensor_angle(which, hand) - *sensor_angle(which, open);
    };
    s.set(sensor, 0, 0.1 + 0.4 * moved(sensor) + 0.1 * moved(glove_neighbour(sensor)));
  }
  return s;
}

std::array<double, 20> angle_values(const anat::HandAngles& h) {
  std::array<double, 20> v{};
  static_assert(sizeof h == sizeof v);
  std::memcpy(v.data(), &h, sizeof h);
  return v;
}

TEST(GloveCalibration, AngleNoiseMatchesANumericDifferenceThroughTheCoupling) {
  GloveCalibration c;
  for (const auto pose : {HandCalibrationPose::open, HandCalibrationPose::grip,
                          HandCalibrationPose::fist, HandCalibrationPose::spread})
    c.capture(pose, full_glove(reference_hand(pose)));
  ASSERT_FALSE(c.fit().has_value());
  constexpr double kNoise = 0.002, kStep = 1e-6;
  // Between open and grip, and past the fist (the end slopes).
  for (const double w : {0.3, 0.7, 1.3}) {
    const GloveSample s = full_glove(anat::lerp(reference_hand(HandCalibrationPose::open),
                                                reference_hand(HandCalibrationPose::grip), w));
    std::array<double, 20> variance{};
    double coupled_gain = 0;  // index MCP by the index–middle abduction sensor
    for (std::size_t i = 0; i < kGloveSensorCount; ++i) {
      if (!s.present.test(i)) continue;
      GloveSample up = s, down = s;
      up.normalized[i] += kStep;
      down.normalized[i] -= kStep;
      const auto a = angle_values(c.angles(up)), b = angle_values(c.angles(down));
      for (std::size_t k = 0; k < 20; ++k) {
        const double gain = (a[k] - b[k]) / (2 * kStep);
        variance[k] += gain * gain;
        if (k == 4 && i == static_cast<std::size_t>(GloveSensor::index_middle)) coupled_gain = gain;
      }
    }
    EXPECT_GT(std::abs(coupled_gain), 0.01) << "the fit found no coupling to check";
    const auto sigma = c.angle_noise(s, kNoise);
    for (std::size_t k = 0; k < 20; ++k) {
      EXPECT_GT(sigma[k], 0.0) << k;
      EXPECT_NEAR(sigma[k], kNoise * std::sqrt(variance[k]), 1e-8) << "angle " << k << ", w " << w;
    }
    // Angles and noise from the one pass: the angles bit for bit.
    GloveCalibration::AngleNoise both{};
    const auto with_noise = angle_values(c.angles(s, kNoise, both));
    const auto alone = angle_values(c.angles(s));
    for (std::size_t k = 0; k < 20; ++k) {
      EXPECT_EQ(std::bit_cast<std::uint64_t>(with_noise[k]), std::bit_cast<std::uint64_t>(alone[k]))
          << k;
      EXPECT_EQ(both[k], sigma[k]) << k;
    }
  }
}

}  // namespace
}  // namespace demtrack::fusion
