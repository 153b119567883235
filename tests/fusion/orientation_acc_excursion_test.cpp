// A punch: the hand accelerates beyond the accelerometer's range for a
// moment, then brakes within it. Skipping only the samples beyond the
// range leaves the braking unbalanced in the inclination low-pass, which
// tilts the estimate for seconds; the filter instead goes back to its
// state before the movement and holds the correction until it is over.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "fusion/orientation_filter.hpp"
#include "tests/fusion/orientation_synthetic.hpp"

namespace demtrack::fusion {
namespace {

using testing::inclination_error;
using testing::kDeg;
using testing::SyntheticImu;

constexpr double kTs = 0.01;  // 100 Hz
constexpr double kG = 9.80665;

// Forward acceleration (m/s², ENU +y) of a punch starting at 0: 0.1 s of a
// half-sine up to 24 g, then 0.2 s of braking, a half-sine down to −12 g
// (the same change of velocity, so the hand ends at rest).
double punch(double t) {
  constexpr double kPi = 3.14159265358979323846;
  if (t < 0.0) return 0.0;
  if (t < 0.1) return 24 * kG * std::sin(kPi * t / 0.1);
  if (t < 0.3) return -12 * kG * std::sin(kPi * (t - 0.1) / 0.2);
  return 0.0;
}

// Ten seconds at rest, five punches a second apart, then rest; the worst
// inclination error from the first punch on (rad).
double worst_tilt(OrientationFilter& f) {
  SyntheticImu imu(Eigen::Quaterniond(Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitX())), kTs);
  double worst = 0.0;
  for (int i = 0; i < 1800; ++i) {
    const double t = i * kTs - 10.0;
    const double a = t >= 0.0 && t < 5.0 ? punch(std::fmod(t, 1.0)) : 0.0;
    const auto s = imu.step(Eigen::Vector3d::Zero(), Eigen::Vector3d(0.0, a, 0.0));
    f.update_dt(kTs, s.gyro, s.acc, &s.mag);
    if (t >= 0.0) worst = std::max(worst, inclination_error(f.orientation(), s.truth));
  }
  return worst;
}

TEST(OrientationAccExcursion, PunchesBeyondTheRangeDoNotTiltTheEstimate) {
  OrientationFilter f(kTs);
  const double worst = worst_tilt(f);
  EXPECT_LT(worst, 0.2 * kDeg);
  EXPECT_EQ(f.counters().acc_excursions, 5u);
  EXPECT_GT(f.counters().implausible_acc, 0u);
  EXPECT_GT(f.counters().acc_held, 5u * 20u);  // at least the braking of each
}

TEST(OrientationAccExcursion, SkippingOnlyTheSamplesBeyondTheRangeTilts) {
  // The behaviour without the rewind and the hold: shows the test above can fail.
  OrientationFilterParams p;
  p.acc_excursion_rewind_s = 0.0;
  p.acc_excursion_hold_s = 0.0;
  OrientationFilter f(kTs, p);
  EXPECT_GT(worst_tilt(f), 2.0 * kDeg);
  EXPECT_EQ(f.counters().acc_excursions, 0u);
}

}  // namespace
}  // namespace demtrack::fusion
