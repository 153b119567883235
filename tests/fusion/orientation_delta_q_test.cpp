// OrientationFilter fed with the device's own orientation increments
// (delta_q, as strapdown-integrating IMUs send them) against the same
// motion fed with one rate sample per period.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "fusion/orientation_filter.hpp"

namespace demtrack::fusion {
namespace {

using Eigen::Quaterniond;
using Eigen::Vector3d;

constexpr double kTs = 0.01;  // 100 Hz, what the trackers send
constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kG = 9.80665;

// A fast swinging motion about two axes that do not commute (what a
// forearm does while waving): rates up to ~15 rad/s.
Quaterniond truth(double t) {
  const double a = 1.2 * std::sin(2 * std::numbers::pi * 2.0 * t);
  const double b = 1.0 * std::sin(2 * std::numbers::pi * 3.0 * t + 0.7);
  return Quaterniond(Eigen::AngleAxisd(a, Vector3d::UnitZ())) *
         Quaterniond(Eigen::AngleAxisd(b, Vector3d::UnitX()));
}

Vector3d body_rate(double t) {
  constexpr double h = 1e-6;
  const Quaterniond d = truth(t - h).conjugate() * truth(t + h);
  const Eigen::AngleAxisd aa(d);
  return aa.axis() * aa.angle() / (2 * h);
}

double inclination_error(const Quaterniond& est, const Quaterniond& q) {
  const Vector3d up_est = est.conjugate() * Vector3d::UnitZ();
  const Vector3d up = q.conjugate() * Vector3d::UnitZ();
  return std::acos(std::clamp(up_est.dot(up), -1.0, 1.0));
}

struct Score {
  double rms_deg = 0;
  OrientationFilterCounters counters;
};

enum class Feed { rate_only, delta_q, broken_delta_q };

// 20 s of the motion; `lost` drops every lost-th sample (0: none).
Score run(Feed feed, int lost = 0) {
  OrientationFilter f(kTs);
  double sum = 0;
  int n = 0;
  for (int k = 1; k <= 2000; ++k) {
    if (lost > 0 && k % lost == 0) continue;
    const double t = k * kTs;
    const Quaterniond q = truth(t);
    const Vector3d acc = q.conjugate() * Vector3d(0, 0, kG);
    Quaterniond dq = truth(t - kTs).conjugate() * q;
    if (feed == Feed::broken_delta_q) dq.coeffs() *= 2.0;
    f.update(static_cast<std::int64_t>(std::llround(t * 1e9)), body_rate(t), acc, nullptr,
             feed == Feed::rate_only ? nullptr : &dq);
    if (t > 2.0) {
      const double e = inclination_error(f.orientation_6d(), q);
      sum += e * e;
      ++n;
    }
  }
  return {std::sqrt(sum / n) / kDeg, f.counters()};
}

TEST(OrientationDeltaQ, IncrementsFollowAFastTwoAxisMotionTheRateCannot) {
  const Score rate = run(Feed::rate_only);
  const Score dq = run(Feed::delta_q);
  std::printf("inclination RMSE: rate %.3f°, delta_q %.3f°\n", rate.rms_deg, dq.rms_deg);
  EXPECT_LT(dq.rms_deg, 0.1);
  EXPECT_GT(rate.rms_deg, 5 * dq.rms_deg);  // what the increments are for
  EXPECT_EQ(dq.counters.invalid_delta_q, 0U);
}

TEST(OrientationDeltaQ, ALostSampleIsBridgedByTheRate) {
  const Score dq = run(Feed::delta_q, 50);  // 2 % lost
  const Score rate = run(Feed::rate_only, 50);
  EXPECT_LT(dq.rms_deg, 0.5 * rate.rms_deg);
}

TEST(OrientationDeltaQ, AnIncrementThatIsNoRotationIsCountedAndTheRateUsed) {
  const Score broken = run(Feed::broken_delta_q);
  const Score rate = run(Feed::rate_only);
  EXPECT_EQ(broken.counters.invalid_delta_q, 2000U);
  EXPECT_DOUBLE_EQ(broken.rms_deg, rate.rms_deg);
}

}  // namespace
}  // namespace demtrack::fusion
