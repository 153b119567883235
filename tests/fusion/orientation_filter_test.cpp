// OrientationFilter against synthetic signals with known ground truth.
#include "fusion/orientation_filter.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include "tests/fusion/orientation_synthetic.hpp"

namespace demtrack::fusion {
namespace {

using testing::angle_between;
using testing::heading_error;
using testing::inclination_error;
using testing::kDeg;
using testing::SyntheticImu;

constexpr double kTs = 0.01;  // 100 Hz

Eigen::Quaterniond tilted(double deg, const Eigen::Vector3d& axis) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(deg * kDeg, axis.normalized()));
}

SyntheticImu noisy_imu(const Eigen::Quaterniond& start, unsigned seed = 7) {
  SyntheticImu imu(start, kTs, seed);
  imu.gyro_noise = 0.2 * kDeg;
  imu.acc_noise = 0.05;
  imu.mag_noise = 0.3;
  return imu;
}

// Feeds n samples with body rate w; returns the last sample's truth.
Eigen::Quaterniond run(OrientationFilter& f, SyntheticImu& imu, int n, const Eigen::Vector3d& w,
                       bool mag = true) {
  for (int i = 0; i < n; ++i) {
    const auto s = imu.step(w);
    f.update_dt(kTs, s.gyro, s.acc, mag ? &s.mag : nullptr);
  }
  return imu.truth();
}

TEST(OrientationFilter, StaticTiltConvergesToTheTrueInclination) {
  for (const auto& start :
       {tilted(30.0, {1, 1, 0}), tilted(80.0, {0, 1, 0}), tilted(150.0, {1, -0.3, 0.2})}) {
    OrientationFilter f(kTs);
    SyntheticImu imu = noisy_imu(start);
    const auto truth = run(f, imu, 500, Eigen::Vector3d::Zero(), false);
    EXPECT_LT(inclination_error(f.orientation(), truth), 0.1 * kDeg);
    EXPECT_FALSE(f.mag_used());
  }
}

TEST(OrientationFilter, UpsideDownStartIsCorrected) {
  OrientationFilter f(kTs);
  SyntheticImu imu(tilted(180.0, {1, 0, 0}), kTs);
  const auto truth = run(f, imu, 400, Eigen::Vector3d::Zero(), false);
  EXPECT_LT(inclination_error(f.orientation(), truth), 0.05 * kDeg);
}

TEST(OrientationFilter, ConstantRotationIsTracked) {
  OrientationFilter f(kTs);
  SyntheticImu imu = noisy_imu(tilted(20.0, {1, 0, 0}));
  run(f, imu, 1500, Eigen::Vector3d::Zero());  // settle heading and inclination
  const Eigen::Vector3d w = Eigen::Vector3d(0.3, -0.5, 1.0).normalized() * (120.0 * kDeg);
  double worst = 0.0;
  for (int i = 0; i < 1000; ++i) {
    const auto s = imu.step(w);
    f.update_dt(kTs, s.gyro, s.acc, &s.mag);
    worst = std::max(worst, angle_between(f.orientation(), s.truth));
  }
  // 10 s of 120 °/s about a skew axis: the 9D estimate stays within 1.5°.
  EXPECT_LT(worst, 1.5 * kDeg);
  EXPECT_FALSE(f.at_rest());
}

TEST(OrientationFilter, GyroBiasIsEstimatedAtRest) {
  OrientationFilter f(kTs);
  SyntheticImu imu = noisy_imu(tilted(25.0, {0.2, 1, 0}));
  imu.gyro_bias = Eigen::Vector3d(0.6, -0.4, 0.9) * kDeg;
  const auto truth = run(f, imu, 2000, Eigen::Vector3d::Zero(), false);
  EXPECT_TRUE(f.at_rest());
  EXPECT_LT((f.gyro_bias() - imu.gyro_bias).norm(), 0.03 * kDeg);
  EXPECT_LT(f.gyro_bias_sigma(), 0.1 * kDeg);
  EXPECT_LT(inclination_error(f.orientation(), truth), 0.1 * kDeg);
}

// A slow, steady turn passes the gyro and accelerometer rest thresholds
// (its rate is far inside the bias range and nothing shakes) but turns the
// gravity direction: it must not be taken for rest, or the turn rate
// becomes the bias estimate.
TEST(OrientationFilter, SlowSteadyTurnIsNotRest) {
  OrientationFilter f(kTs);
  SyntheticImu imu = noisy_imu(tilted(25.0, {0.2, 1, 0}));
  imu.gyro_bias = Eigen::Vector3d(0.6, -0.4, 0.9) * kDeg;
  run(f, imu, 2000, Eigen::Vector3d::Zero(), false);  // at rest: the bias converges
  ASSERT_TRUE(f.at_rest());
  ASSERT_LT((f.gyro_bias() - imu.gyro_bias).norm(), 0.03 * kDeg);
  // 0.3 °/s about a horizontal axis of the sensor's for 8 s.
  const Eigen::Vector3d turn_axis =
      (imu.truth().conjugate() * Eigen::Vector3d::UnitX()).normalized();
  bool rest_seen = false;
  for (int i = 0; i < 800; ++i) {
    const auto s = imu.step(turn_axis * (0.3 * kDeg));
    f.update_dt(kTs, s.gyro, s.acc, nullptr);
    if (i > 300) rest_seen = rest_seen || f.at_rest();  // the turn shows within ~2 s
  }
  EXPECT_FALSE(rest_seen);
  EXPECT_LT((f.gyro_bias() - imu.gyro_bias).norm(), 0.06 * kDeg)
      << "bias estimate pulled toward the turn rate";
  // Without the tilt check the same turn is rest and corrupts the bias.
  OrientationFilterParams p;
  p.rest_tilt_floor_deg = 0;
  p.rest_tilt_rate_dps = 0;
  OrientationFilter g(kTs, p);
  SyntheticImu imu2 = noisy_imu(tilted(25.0, {0.2, 1, 0}));
  imu2.gyro_bias = imu.gyro_bias;
  run(g, imu2, 2000, Eigen::Vector3d::Zero(), false);
  for (int i = 0; i < 800; ++i) {
    const auto s = imu2.step(turn_axis * (0.3 * kDeg));
    g.update_dt(kTs, s.gyro, s.acc, nullptr);
  }
  EXPECT_TRUE(g.at_rest());
  EXPECT_GT((g.gyro_bias() - imu2.gyro_bias).norm(), 0.1 * kDeg);
}

TEST(OrientationFilter, GyroBiasIsEstimatedInMotion) {
  // Never at rest (30 °/s about a skew body axis), no magnetometer: only the
  // inclination corrections carry the bias information.
  OrientationFilterParams p;
  p.rest_bias_estimation = false;
  OrientationFilter f(kTs, p);
  SyntheticImu imu = noisy_imu(tilted(10.0, {1, 0, 0}));
  imu.gyro_bias = Eigen::Vector3d(0.8, -0.6, 0.5) * kDeg;
  const Eigen::Vector3d w = Eigen::Vector3d(0.6, 0.3, 1.0).normalized() * (30.0 * kDeg);
  run(f, imu, 12000, w, false);  // 120 s
  const double err = (f.gyro_bias() - imu.gyro_bias).norm();
  EXPECT_LT(err, 0.2 * imu.gyro_bias.norm()) << "bias error " << err / kDeg << " °/s";
  for (int k = 0; k < 3; ++k) {
    EXPECT_GT(f.gyro_bias()[k] * imu.gyro_bias[k], 0.0) << "axis " << k;
  }

  // Without motion bias estimation the same run keeps the full bias.
  p.motion_bias_estimation = false;
  OrientationFilter g(kTs, p);
  SyntheticImu imu2 = noisy_imu(tilted(10.0, {1, 0, 0}));
  imu2.gyro_bias = imu.gyro_bias;
  run(g, imu2, 3000, w, false);
  EXPECT_EQ(g.gyro_bias(), Eigen::Vector3d::Zero());
}

TEST(OrientationFilter, VerticalBiasFromTheMagnetometerWhenEnabled) {
  // Turning back and forth about the vertical with a bias about the vertical:
  // gravity cannot see it; the heading corrections can, if allowed to.
  auto run_with = [](bool mag_bias) {
    OrientationFilterParams p;
    p.rest_bias_estimation = false;
    p.mag_bias_estimation = mag_bias;
    // The bias learns from the heading corrections; a 0.5 °/s bias makes
    // innovations beyond the gate that it holds back for seconds.
    p.mag_innovation_gate_deg = 0.0;
    OrientationFilter f(kTs, p);
    SyntheticImu imu = noisy_imu(tilted(10.0, {1, 0, 0}));
    imu.gyro_bias = Eigen::Vector3d(0.0, 0.0, 0.5) * kDeg;
    for (int i = 0; i < 12000; ++i) {
      const auto s = imu.step(Eigen::Vector3d(0, 0, 30.0 * kDeg * std::cos(i * 0.001)));
      f.update_dt(kTs, s.gyro, s.acc, &s.mag);
    }
    return f.gyro_bias();
  };
  EXPECT_NEAR(run_with(true).z(), 0.5 * kDeg, 0.05 * kDeg);
  // Gravity alone sees only the part of the bias that the 10° tilt makes
  // horizontal.
  EXPECT_GT(std::abs(run_with(false).z() - 0.5 * kDeg), 0.15 * kDeg);
}

TEST(OrientationFilter, HeadingComesFromTheMagnetometer) {
  for (const double yaw : {40.0, -135.0, 179.0}) {
    OrientationFilter f(kTs);
    const auto start = tilted(yaw, {0, 0, 1}) * tilted(15.0, {1, 0, 0});
    SyntheticImu imu = noisy_imu(start);
    const auto truth = run(f, imu, 1500, Eigen::Vector3d::Zero());
    EXPECT_TRUE(f.mag_used());
    EXPECT_LT(std::abs(heading_error(f.orientation(), truth)), 0.3 * kDeg) << "yaw " << yaw;
    EXPECT_LT(angle_between(f.orientation(), truth), 0.3 * kDeg);
    // The 6D orientation keeps the initial heading as its own reference.
    EXPECT_GT(std::abs(heading_error(f.orientation_6d(), truth)), 10.0 * kDeg);
  }
}

// Returns the largest heading error during a 20 s disturbance that adds a
// field of 25 µT pointing east to the earth field, after 30 s undisturbed.
double heading_error_under_disturbance(bool rejection, bool* detected) {
  OrientationFilterParams p;
  p.mag_disturbance_rejection = rejection;
  OrientationFilter f(kTs, p);
  SyntheticImu imu = noisy_imu(tilted(30.0, {0, 0, 1}));
  // Slow turning so the disturbance detector has a reference at the start.
  const Eigen::Vector3d w(0.0, 0.0, 25.0 * kDeg);
  run(f, imu, 3000, w);
  imu.mag_disturbance_enu = Eigen::Vector3d(25.0, 0.0, 0.0);
  double worst = 0.0;
  *detected = true;
  for (int i = 0; i < 2000; ++i) {
    const auto s = imu.step(w);
    f.update_dt(kTs, s.gyro, s.acc, &s.mag);
    worst = std::max(worst, std::abs(heading_error(f.orientation(), s.truth)));
    if (i > 50 && !f.mag_disturbed()) *detected = false;
  }
  return worst;
}

TEST(OrientationFilter, MagneticDisturbanceIsRejected) {
  bool detected = false;
  const double with = heading_error_under_disturbance(true, &detected);
  EXPECT_TRUE(detected);
  EXPECT_LT(with, 1.0 * kDeg);
  bool ignored = false;
  const double without = heading_error_under_disturbance(false, &ignored);
  // The disturbed field points ~50° off north: trusting it costs tens of
  // degrees, rejecting it costs only the gyro's drift.
  EXPECT_GT(without, 20.0 * kDeg);
}

// A field from the side that the norm and dip checks cannot see: after
// 30 s of slow turning, 6 µT horizontal and across the earth field's
// horizontal part (turning it by ~17°; norm +0.8 %, dip −1.5°) rises and
// falls over 4 s, as a tool brought near and taken away. Returns the
// largest heading error during it and the next 4 s.
double heading_error_under_side_field(const OrientationFilterParams& p,
                                      OrientationFilterCounters* counters) {
  OrientationFilter f(kTs, p);
  SyntheticImu imu = noisy_imu(tilted(30.0, {0, 0, 1}));
  const Eigen::Vector3d w(0.0, 0.0, 25.0 * kDeg);
  run(f, imu, 3000, w);
  double worst = 0.0;
  for (int i = 0; i < 800; ++i) {
    const double x = std::min(i / 400.0, 1.0);
    const double envelope = std::sin(3.14159265358979323846 * x);
    imu.mag_disturbance_enu = Eigen::Vector3d(6.0 * envelope * envelope, 0.0, 0.0);
    const auto s = imu.step(w);
    f.update_dt(kTs, s.gyro, s.acc, &s.mag);
    worst = std::max(worst, std::abs(heading_error(f.orientation(), s.truth)));
  }
  *counters = f.counters();
  return worst;
}

TEST(OrientationFilter, SideFieldIsHeldBackByTheInnovationGate) {
  OrientationFilterCounters c;
  const double with = heading_error_under_side_field({}, &c);
  EXPECT_LT(with, 1.0 * kDeg);
  EXPECT_GT(c.mag_innovation_held, 100u);
  OrientationFilterParams off;
  off.mag_innovation_gate_deg = 0.0;
  const double without = heading_error_under_side_field(off, &c);
  EXPECT_EQ(c.mag_innovation_held, 0u);
  std::printf("  worst heading error: %.2f deg with the gate, %.2f deg without\n", with / kDeg,
              without / kDeg);
  // The field passes the norm and dip checks: without the gate the heading
  // follows a good part of the 17°.
  EXPECT_GT(without, 2.0 * kDeg);
}

TEST(OrientationFilter, PersistentHeadingErrorIsCorrectedThroughTheGate) {
  // The estimate is 20° off (as after a long disturbance): the innovation
  // stays beyond the gate, so after the persistence time it corrects the
  // heading as usual.
  OrientationFilter f(kTs);
  SyntheticImu imu = noisy_imu(tilted(30.0, {0, 0, 1}));
  const Eigen::Vector3d w(0.0, 0.0, 25.0 * kDeg);
  run(f, imu, 3000, w);
  ASSERT_LT(std::abs(heading_error(f.orientation(), imu.truth())), 1.0 * kDeg);
  // Turn the field under the filter by 20° (the sensor met a building's
  // own field): the same field, seen turned, in which the estimate is
  // now 20° off.
  const Eigen::Quaterniond turn(Eigen::AngleAxisd(20.0 * kDeg, Eigen::Vector3d::UnitZ()));
  imu.field_enu = turn * imu.field_enu;
  run(f, imu, 6000, w);  // 60 s: the gate's 3 s, then several tau_mag
  EXPECT_LT(std::abs(heading_error(f.orientation(), turn.conjugate() * imu.truth())), 1.0 * kDeg);
  EXPECT_GT(f.counters().mag_innovation_held, 250u);
}

// A tool near the sensor while the first heading forms: at rest, a field
// 15 µT east and 15 µT down (norm +30 %, heading 37° off north) from t = 1 s
// to 4 s, more than half of the window so far. Returns the heading error
// at t = 5 s.
double first_heading_error_with_early_disturbance(const OrientationFilterParams& p,
                                                  OrientationFilterCounters* counters) {
  OrientationFilter f(kTs, p);
  SyntheticImu imu = noisy_imu(tilted(10.0, {1, 0, 0}));
  for (int i = 0; i < 500; ++i) {
    imu.mag_disturbance_enu =
        (i >= 100 && i < 400) ? Eigen::Vector3d(15, 0, -15) : Eigen::Vector3d::Zero();
    const auto s = imu.step(Eigen::Vector3d::Zero());
    f.update_dt(kTs, s.gyro, s.acc, &s.mag);
  }
  *counters = f.counters();
  return std::abs(heading_error(f.orientation(), imu.truth()));
}

TEST(OrientationFilter, FirstHeadingIgnoresAnEarlyDisturbance) {
  OrientationFilterCounters c;
  const double with = first_heading_error_with_early_disturbance({}, &c);
  EXPECT_LT(with, 1.0 * kDeg);
  EXPECT_GE(c.mag_init_skipped, 250u);  // most of the 300 disturbed samples
  EXPECT_EQ(c.mag_init_restarts, 0u);
  // Without disturbance rejection the 3 s are most of the first heading's
  // headings, and its median is one of them: tens of degrees off.
  OrientationFilterParams off;
  off.mag_disturbance_rejection = false;
  const double without = first_heading_error_with_early_disturbance(off, &c);
  EXPECT_GT(without, 8.0 * kDeg);
}

TEST(OrientationFilter, FirstHeadingRestartsWhenTheStartFieldWasDisturbed) {
  // The sensor starts next to a magnet (3 s), then sees the earth field: once
  // that field is accepted (5 s later), the first heading is averaged again
  // in it alone.
  OrientationFilter f(kTs);
  SyntheticImu imu = noisy_imu(tilted(10.0, {0, 1, 0}));
  double error_at_7s = 0;
  for (int i = 0; i < 1000; ++i) {
    imu.mag_disturbance_enu = i < 300 ? Eigen::Vector3d(15, 0, -15) : Eigen::Vector3d::Zero();
    const auto s = imu.step(Eigen::Vector3d::Zero());
    f.update_dt(kTs, s.gyro, s.acc, &s.mag);
    if (i == 699) error_at_7s = std::abs(heading_error(f.orientation(), imu.truth()));
  }
  EXPECT_EQ(f.counters().mag_init_restarts, 1u);
  // Before the restart the heading is the magnet's (~37° off).
  EXPECT_GT(error_at_7s, 20.0 * kDeg);
  EXPECT_LT(std::abs(heading_error(f.orientation(), imu.truth())), 1.0 * kDeg);
  EXPECT_FALSE(f.mag_disturbed());
}

TEST(OrientationFilter, NonFiniteSamplesAreSkippedAndCounted) {
  OrientationFilter f(kTs);
  SyntheticImu imu = noisy_imu(tilted(35.0, {1, 2, 0}));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 1500; ++i) {
    auto s = imu.step(Eigen::Vector3d::Zero());
    if (i % 10 == 3) s.gyro.y() = nan;
    if (i % 10 == 5) s.acc.z() = inf;
    if (i % 10 == 7) s.mag.x() = nan;
    if (i % 100 == 9) s.acc.setZero();
    f.update_dt(kTs, s.gyro, s.acc, &s.mag);
    const Eigen::Quaterniond q = f.orientation();
    ASSERT_TRUE(q.coeffs().allFinite()) << "sample " << i;
    ASSERT_NEAR(q.norm(), 1.0, 1e-12);
  }
  EXPECT_EQ(f.counters().samples, 1500u);
  EXPECT_EQ(f.counters().non_finite_gyro, 150u);
  EXPECT_EQ(f.counters().used, 1350u);
  EXPECT_EQ(f.counters().non_finite_acc, 150u);
  EXPECT_EQ(f.counters().non_finite_mag, 150u);
  EXPECT_EQ(f.counters().zero_acc, 15u);
  EXPECT_LT(angle_between(f.orientation(), imu.truth()), 0.5 * kDeg);
  EXPECT_TRUE(f.gyro_bias().allFinite());
}

TEST(OrientationFilter, TimestampsGapsAndDisorderAreHandled) {
  OrientationFilter f(kTs);
  SyntheticImu imu = noisy_imu(tilted(20.0, {0, 1, 0}));
  std::int64_t t = 1'000'000'000;
  for (int i = 0; i < 1200; ++i) {
    const auto s = imu.step(Eigen::Vector3d::Zero());
    t += 10'000'000;
    if (i == 600) t += 5'000'000'000;  // a 5 s gap
    f.update(t, s.gyro, s.acc, &s.mag);
    if (i == 700) f.update(t, s.gyro, s.acc, &s.mag);               // repeated
    if (i == 701) f.update(t - 20'000'000, s.gyro, s.acc, &s.mag);  // backwards
  }
  EXPECT_EQ(f.counters().time_gaps, 1u);
  EXPECT_EQ(f.counters().non_monotonic_time, 2u);
  EXPECT_EQ(f.counters().used, 1200u);
  EXPECT_LT(angle_between(f.orientation(), imu.truth()), 0.5 * kDeg);

  OrientationFilter g(kTs);
  const auto s = imu.step(Eigen::Vector3d::Zero());
  g.update_dt(0.0, s.gyro, s.acc);
  g.update_dt(std::numeric_limits<double>::quiet_NaN(), s.gyro, s.acc);
  EXPECT_EQ(g.counters().bad_dt, 2u);
  EXPECT_EQ(g.counters().used, 0u);
}

TEST(OrientationFilter, GapIntegratesOneNominalPeriodOnly) {
  OrientationFilter f(kTs);
  const Eigen::Vector3d w(0.0, 0.0, 1.0);  // 1 rad/s about z
  const Eigen::Vector3d acc(0.0, 0.0, 9.81);
  f.update(0, w, acc);
  const double before = f.orientation_6d().angularDistance(Eigen::Quaterniond::Identity());
  f.update(3'000'000'000, w, acc);  // 3 s later: a gap
  const double after = f.orientation_6d().angularDistance(Eigen::Quaterniond::Identity());
  EXPECT_NEAR(before, kTs * 1.0, 1e-12);
  EXPECT_NEAR(after, 2.0 * kTs * 1.0, 1e-9);
}

TEST(OrientationFilter, IsDeterministic) {
  auto trace = [] {
    OrientationFilter f(kTs);
    SyntheticImu imu = noisy_imu(tilted(40.0, {1, 0, 1}), 99);
    std::vector<double> out;
    for (int i = 0; i < 2000; ++i) {
      const auto s = imu.step(Eigen::Vector3d(0.2, -0.1, 0.4) * std::sin(i * 0.01));
      f.update_dt(kTs, s.gyro, s.acc, &s.mag);
      const auto q = f.orientation();
      out.insert(out.end(), {q.w(), q.x(), q.y(), q.z()});
    }
    return out;
  };
  const auto a = trace();
  const auto b = trace();
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) ASSERT_EQ(a[i], b[i]) << i;
}

TEST(OrientationFilter, NonGravityAccelerationIsLargelyIgnored) {
  // A sensor shaken back and forth at 1 Hz with ±5 m/s² (half a g) while
  // tilted: the inclination estimate stays within half a degree, where an
  // accelerometer-only tilt would be off by up to ~27°.
  OrientationFilter f(kTs);
  SyntheticImu imu = noisy_imu(tilted(20.0, {1, 0, 0}));
  run(f, imu, 500, Eigen::Vector3d::Zero());
  double worst = 0.0;
  for (int i = 0; i < 3000; ++i) {
    // x(t) = X (1 - cos wt): starts at rest, oscillates about x = X.
    const double a = 5.0 * std::cos(2.0 * std::numbers::pi * 1.0 * i * kTs);
    const auto s = imu.step(Eigen::Vector3d::Zero(), Eigen::Vector3d(a, 0.0, 0.0));
    f.update_dt(kTs, s.gyro, s.acc, &s.mag);
    worst = std::max(worst, inclination_error(f.orientation(), s.truth));
  }
  EXPECT_LT(worst, 0.5 * kDeg);
}

}  // namespace
}  // namespace demtrack::fusion
