// TwoAxisHeading on a synthetic two-axis joint: a parent that turns and
// tilts, a child that flexes about an axis fixed in the parent and twists
// about one fixed in itself, the child's heading reference off by a known
// angle.
#include "fusion/two_axis_heading.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace demtrack::fusion {
namespace {

using Eigen::AngleAxisd;
using Eigen::Quaterniond;
using Eigen::Vector3d;

constexpr double kDeg = 3.14159265358979323846 / 180.0;

Quaterniond about_up(double rad) { return Quaterniond(AngleAxisd(rad, Vector3d::UnitZ())); }

struct Joint {
  Vector3d parent_axis = Vector3d::UnitY();  // flexion, in the parent's frame
  Vector3d child_axis = Vector3d::UnitX();   // twist, in the child's frame
};

// A joint through varied poses: the parent turns about the vertical and
// tilts by up to ~50°, the joint flexes 10–130° and twists ±60°, each on
// its own period so the poses do not repeat within a minute.
struct Pose {
  Quaterniond parent, child;
};
Pose pose_at(const Joint& j, double t) {
  const Quaterniond parent = about_up(1.2 * std::sin(0.31 * t)) *
                             Quaterniond(AngleAxisd(0.6 * std::sin(0.53 * t), Vector3d::UnitX())) *
                             Quaterniond(AngleAxisd(0.5 * std::cos(0.41 * t), Vector3d::UnitY()));
  const Quaterniond local =
      Quaterniond(AngleAxisd(1.22 + 1.05 * std::sin(0.77 * t), j.parent_axis)) *
      Quaterniond(AngleAxisd(1.05 * std::sin(0.29 * t + 1.0), j.child_axis));
  return {parent, parent * local};
}

std::int64_t ns(double t) { return std::llround(t * 1e9); }

// The joint above is an exact hinge-and-twist: its violation is only the
// error a test adds, so the filter may be told what a hinge's violation
// is (the default allows for a real elbow's, which is not quite a hinge).
TwoAxisHeadingParams exact_joint() {
  TwoAxisHeadingParams p;
  p.noise_deg = 1.0;
  return p;
}

// Runs `seconds` at `rate_hz` with the child's heading reference off by
// `error(t)` (so the right correction is +error) and returns the last
// correction.
template <typename Error>
double run(TwoAxisHeading& f, const Joint& j, double seconds, double rate_hz, Error error,
           double t0 = 0) {
  double out = 0;
  const auto frames = std::llround(seconds * rate_hz);
  for (long long k = 0; k < frames; ++k) {
    const double t = t0 + static_cast<double>(k) / rate_hz;
    const Pose p = pose_at(j, t);
    out = f.update(ns(t), p.parent, about_up(-error(t)) * p.child);
  }
  return out;
}

TEST(TwoAxisHeading, RecoversTheChildsHeadingError) {
  const Joint j;
  TwoAxisHeading f(j.parent_axis, j.child_axis, exact_joint());
  const double got = run(f, j, 60, 100, [](double) { return 4 * kDeg; });
  // A little short of it: the pull back to the IMUs' own headings (revert
  // over 30 s) against the frames' (about 2 s here) leaves ~6 %.
  EXPECT_NEAR(got, 4 * kDeg, 0.4 * kDeg);
  EXPECT_NEAR(f.axis_offset(), 0.0, 0.005);
  EXPECT_LT(f.sigma(), 1.5 * kDeg);
  // Allowing for a real elbow's violation, each frame counts for less and
  // the pull back leaves more, but most of the error is still found.
  TwoAxisHeading loose(j.parent_axis, j.child_axis);
  const double found = run(loose, j, 60, 100, [](double) { return 4 * kDeg; });
  EXPECT_GT(found, 3.2 * kDeg);
  EXPECT_LT(found, got);
}

TEST(TwoAxisHeading, NoErrorGivesNoCorrection) {
  const Joint j;
  TwoAxisHeading f(j.parent_axis, j.child_axis);
  EXPECT_NEAR(run(f, j, 60, 100, [](double) { return 0.0; }), 0.0, 1e-9);
}

// A real elbow's axes are not perpendicular (its carrying angle). Taken
// as perpendicular, the offset would be read as heading; estimated, it is
// separated from it.
TEST(TwoAxisHeading, SeparatesTheAxesOffsetFromTheHeading) {
  Joint j;
  j.child_axis = Vector3d(std::cos(10 * kDeg), std::sin(10 * kDeg), 0);  // 80° from the first
  TwoAxisHeading estimated(j.parent_axis, j.child_axis);
  const auto err = [](double) { return 4 * kDeg; };
  EXPECT_NEAR(run(estimated, j, 60, 100, err), 4 * kDeg, 0.5 * kDeg);
  EXPECT_NEAR(estimated.axis_offset(), std::cos(80 * kDeg), 0.005);

  TwoAxisHeadingParams assumed;
  assumed.axis_offset_deg = 0;
  TwoAxisHeading perpendicular(j.parent_axis, j.child_axis, assumed);
  run(perpendicular, j, 60, 100, err);
  EXPECT_EQ(perpendicular.axis_offset(), 0.0);
  EXPECT_GT(std::abs(perpendicular.correction() - 4 * kDeg), 1 * kDeg)
      << perpendicular.correction() / kDeg;
}

// A child whose twist axis is vertical (a forearm hanging straight down)
// cannot show a turn about the vertical: the filter keeps its prior.
TEST(TwoAxisHeading, AVerticalChildAxisSaysNothing) {
  TwoAxisHeading f(Vector3d::UnitY(), Vector3d::UnitX());
  const Quaterniond down(AngleAxisd(-3.14159265358979323846 / 2, Vector3d::UnitY()));  // x → −z
  for (int k = 0; k < 2000; ++k) {
    const double t = 0.01 * k;
    const Quaterniond parent = about_up(0.8 * std::sin(0.5 * t));
    const Quaterniond child =
        parent * down * Quaterniond(AngleAxisd(std::sin(t), Vector3d::UnitX()));
    f.update(ns(t), parent, about_up(-5 * kDeg) * child);
  }
  EXPECT_EQ(f.correction(), 0.0);
  EXPECT_NEAR(f.sigma(), 3 * kDeg, 1e-9);  // the stationary spread
}

// The frame's variance scales with 1/dt: the same motion at 100 Hz and
// 1 kHz gives the same estimate.
TEST(TwoAxisHeading, IndependentOfTheFrameRate) {
  const Joint j;
  const auto err = [](double t) { return (2 + 2 * std::sin(0.1 * t)) * kDeg; };
  for (const double seconds : {2.0, 5.0, 20.0}) {
    TwoAxisHeading a(j.parent_axis, j.child_axis), b(j.parent_axis, j.child_axis);
    EXPECT_NEAR(run(a, j, seconds, 100, err), run(b, j, seconds, 1000, err), 0.1 * kDeg)
        << seconds << " s";
  }
}

// Gyro drift in 6D turns the child's heading steadily; the frames confirm
// it far faster than the correction reverts, so it is followed.
TEST(TwoAxisHeading, FollowsASteadyDrift) {
  const Joint j;
  TwoAxisHeading f(j.parent_axis, j.child_axis, exact_joint());
  const auto drift = [](double t) { return 0.1 * kDeg * t; };  // 6°/min
  const double got = run(f, j, 60, 100, drift);
  EXPECT_NEAR(got, drift(60), 0.5 * kDeg);
}

// Unconfirmed, the correction reverts towards 0 over revert_s: each IMU's
// own heading reference is right on average.
TEST(TwoAxisHeading, RevertsWhenThePosesStopConfirmingIt) {
  const Joint j;
  TwoAxisHeading f(j.parent_axis, j.child_axis);
  const double learnt = run(f, j, 60, 100, [](double) { return 4 * kDeg; });
  const Quaterniond down(AngleAxisd(-3.14159265358979323846 / 2, Vector3d::UnitY()));
  for (int k = 1; k <= 3000; ++k) f.update(ns(60 + 0.01 * k), Quaterniond::Identity(), down);
  EXPECT_NEAR(f.correction(), learnt * std::exp(-30.0 / 30.0), 0.02 * kDeg);
}

// After a heading reset the correction is kept but its uncertainty is the
// prior's again: it keeps its value and follows new evidence faster.
TEST(TwoAxisHeading, ForgetKeepsTheValueAndWidensItsUncertainty) {
  const Joint j;
  TwoAxisHeading kept(j.parent_axis, j.child_axis), forgot(j.parent_axis, j.child_axis);
  run(kept, j, 60, 100, [](double) { return 4 * kDeg; });
  run(forgot, j, 60, 100, [](double) { return 4 * kDeg; });
  const double before = forgot.correction();
  forgot.forget();
  EXPECT_EQ(forgot.correction(), before);
  EXPECT_NEAR(forgot.sigma(), 3 * kDeg, 1e-12);
  const auto none = [](double) { return 0.0; };
  EXPECT_LT(std::abs(run(forgot, j, 1, 100, none, 60)), std::abs(run(kept, j, 1, 100, none, 60)));
}

TEST(TwoAxisHeading, NonFiniteInputLeavesTheStateAlone) {
  const Joint j;
  TwoAxisHeading f(j.parent_axis, j.child_axis);
  const double learnt = run(f, j, 30, 100, [](double) { return 4 * kDeg; });
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double sigma = f.sigma();
  f.update(ns(30.005), Quaterniond(nan, 0, 0, 0), Quaterniond::Identity());
  f.update(ns(30.01), Quaterniond::Identity(), Quaterniond(1, nan, 0, 0));
  const Pose p = pose_at(j, 30.015);
  f.update(ns(30.015), p.parent, p.child, nan);
  EXPECT_NEAR(f.correction(), learnt, 0.005 * kDeg);  // the prediction's decay over 20 ms only
  EXPECT_TRUE(std::isfinite(f.sigma()));
  EXPECT_GE(f.sigma(), sigma);
}

// The same violation counts for less while the joint turns fast: a
// violation then is mostly the IMUs' dynamic errors, and held as heading
// it would outlast the motion.
TEST(TwoAxisHeading, AFastJointTrustsItsViolationLess) {
  const Joint j;
  TwoAxisHeading still(j.parent_axis, j.child_axis);
  TwoAxisHeading fast(j.parent_axis, j.child_axis);
  double at_rest = 0, turning = 0;
  for (int k = 0; k < 200; ++k) {  // 2 s at 100 Hz, the child 4° off
    const double t = k / 100.0;
    const Pose p = pose_at(j, t);
    const Quaterniond child = about_up(-4 * kDeg) * p.child;
    at_rest = still.update(ns(t), p.parent, child, 0.0);
    turning = fast.update(ns(t), p.parent, child, 6.0);  // rad/s, a swing of the forearm
  }
  EXPECT_GT(at_rest, 0.5 * kDeg);
  EXPECT_GT(turning, 0.0);
  EXPECT_LT(turning, 0.7 * at_rest);  // 0.47° against 0.79° here
  EXPECT_LT(still.sigma(), fast.sigma());
}

// A frame whose violation is far beyond the model (a joint outside it, an
// interpolation across a fast motion) is not taken as heading.
TEST(TwoAxisHeading, AViolationBeyondTheModelIsNotUsed) {
  const Joint j;
  // The child's axis 50° from perpendicular to the parent's, in a pose
  // where a turn about the vertical would show (sensitivity cos 50°).
  const Quaterniond child = Quaterniond::FromTwoVectors(
      Vector3d::UnitX(), Vector3d(std::cos(50 * kDeg), std::sin(50 * kDeg), 0));
  TwoAxisHeading gated(j.parent_axis, j.child_axis);
  TwoAxisHeadingParams p;
  p.max_violation_deg = 90;
  TwoAxisHeading ungated(j.parent_axis, j.child_axis, p);
  for (TwoAxisHeading* f : {&gated, &ungated}) {
    f->update(0, Quaterniond::Identity(), child);
    f->update(ns(0.01), Quaterniond::Identity(), child);
  }
  EXPECT_EQ(gated.correction(), 0.0);
  EXPECT_GT(std::abs(ungated.correction()), 0.1 * kDeg);
}

}  // namespace
}  // namespace demtrack::fusion
