// The first heading as a median: HeadingMedian on its own, and the
// filter's first heading with a sideways field the disturbance detector
// cannot see during part of its window.
#include "fusion/orientation_heading_median.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "fusion/orientation_filter.hpp"
#include "tests/fusion/orientation_synthetic.hpp"

namespace demtrack::fusion {
namespace {

using testing::heading_error;
using testing::kDeg;
using testing::SyntheticImu;

TEST(HeadingMedian, IsTheMiddleHeadingAndIgnoresAMinorityFarAway) {
  HeadingMedian m;
  EXPECT_NEAR(m.add(0.10), 0.10, 1e-12);
  EXPECT_NEAR(m.add(0.30), 0.20, 1e-12);  // even count: the mean of the middle two
  EXPECT_NEAR(m.add(0.20), 0.20, 1e-12);
  for (int i = 0; i < 2; ++i) m.add(1.5);  // two of five far off
  EXPECT_NEAR(m.add(0.25), 0.275, 1e-12);  // 0.1 0.2 0.25 | 0.3 1.5 1.5: (0.25 + 0.3) / 2
  m.reset();
  EXPECT_EQ(m.size(), 0u);
  EXPECT_NEAR(m.add(-0.4), -0.4, 1e-12);
}

TEST(HeadingMedian, HeadingsAcrossPlusMinusPiStayTogether) {
  HeadingMedian m;
  const double pi = std::numbers::pi;
  m.add(pi - 0.01);
  m.add(-pi + 0.03);  // 0.04 further on, across the cut
  const double med = m.add(pi - 0.02);
  EXPECT_NEAR(std::remainder(med - (pi - 0.01), 2 * pi), 0.0, 1e-12);
}

TEST(HeadingMedian, KeepsAtMostItsLimit) {
  HeadingMedian m;
  for (std::size_t i = 0; i < HeadingMedian::kMaxHeadings + 10; ++i) m.add(0.001);
  EXPECT_EQ(m.size(), HeadingMedian::kMaxHeadings);
}

// A static sensor facing 40° east of north, its heading formed afresh
// (as after a hard-iron fit); from 1 s to 3.5 s of the new heading's 9 s
// a horizontal field of 6 µT across the earth's turns the measured
// heading by ~17° while changing the field's norm by 0.8 % and its dip by
// ~1° — inside the detector's limits, so only the way the heading is
// formed keeps it out.
TEST(OrientationFilterFirstHeading, ASidewaysFieldInPartOfTheWindowBarelyMovesIt) {
  constexpr double kTs = 0.01;
  const Eigen::Quaterniond facing(Eigen::AngleAxisd(-40.0 * kDeg, Eigen::Vector3d::UnitZ()));
  OrientationFilter f(kTs);
  SyntheticImu imu(facing, kTs, 3);
  imu.mag_noise = 0.25;
  const auto feed = [&](int n, int from, int to, const Eigen::Vector3d& field) {
    for (int i = 0; i < n; ++i) {
      imu.mag_disturbance_enu = (i >= from && i < to) ? field : Eigen::Vector3d::Zero();
      const auto s = imu.step(Eigen::Vector3d::Zero());
      f.update_dt(kTs, s.gyro, s.acc, &s.mag);
    }
  };
  feed(1000, 0, 0, Eigen::Vector3d::Zero());  // the power-on heading, undisturbed
  f.restart_heading_average();
  // Across the horizontal earth field (+y): along +x.
  feed(900, 100, 350, Eigen::Vector3d(6.0, 0.0, 0.0));
  EXPECT_EQ(f.counters().mag_init_skipped, 0u) << "the detector saw the field: no test";
  // A mean of the window would be 17° × 2.5 / 9 ≈ 4.7° off.
  EXPECT_LT(std::abs(heading_error(f.orientation(), imu.truth())), 0.5 * kDeg);
}

}  // namespace
}  // namespace demtrack::fusion
