// The glove filter: angles and rates of a hand from noisy reports, by a
// constant-velocity Kalman filter, smoothed over the reports after a
// frame's time.
#include "fusion/glove_rate_filter.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <deque>
#include <random>

namespace demtrack::fusion {
namespace {

constexpr std::int64_t kPeriod = 13'333'333;  // a 75 Hz glove

// Every angle of the hand at θ(t) = base + rate·t (t in s).
anat::HandAngles ramp(double t, double base, double rate) {
  anat::HandAngles h;
  const double v = base + rate * t;
  h.thumb = {v, v, v, v};
  for (auto& f : h.fingers) f = {v, v, v, v};
  return h;
}

TEST(GloveRateFilter, ARampsRateIsFoundWithoutDifferencingItsNoise) {
  GloveRateFilterParams params;
  GloveRateFilter filter(params);
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, params.angle_noise);
  constexpr double kRate = 0.8;  // rad/s
  double filtered_sq = 0, differenced_sq = 0;
  int n = 0;
  double last = 0;
  for (int k = 0; k < 300; ++k) {
    const double t = k * kPeriod * 1e-9;
    anat::HandAngles z = ramp(t, 0.2, kRate);
    z.fingers[0].mcp_flexion += noise(rng);
    const GloveState& s = filter.update(k * kPeriod, z);
    if (k >= 100) {  // converged
      filtered_sq += std::pow(s.rate.fingers[0].mcp_flexion - kRate, 2);
      differenced_sq += std::pow((z.fingers[0].mcp_flexion - last) / (kPeriod * 1e-9) - kRate, 2);
      ++n;
    }
    last = z.fingers[0].mcp_flexion;
    // The noiseless angles follow the ramp exactly once the rate is found.
    if (k >= 100) {
      EXPECT_NEAR(s.rate.fingers[1].pip_flexion, kRate, 1e-6);
    }
  }
  const double filtered = std::sqrt(filtered_sq / n);
  const double differenced = std::sqrt(differenced_sq / n);
  EXPECT_LT(filtered, differenced / 2.5)
      << "filtered " << filtered << ", differenced " << differenced << " rad/s";
}

TEST(GloveRateFilter, SmoothedBetweenReportsOnARampIsExact) {
  GloveRateFilter filter;
  std::deque<GloveState> history;
  for (int k = 0; k < 60; ++k)
    history.push_back(filter.update(k * kPeriod, ramp(k * kPeriod * 1e-9, 0.1, -0.5)));
  // Between two reports, a third of the way: the ramp's value and rate.
  const std::int64_t t = 50 * kPeriod + kPeriod / 3;
  const auto s = filter.at(history, t);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->t_ns, t);
  EXPECT_NEAR(s->angle.fingers[2].dip_flexion, 0.1 - 0.5 * t * 1e-9, 1e-6);
  EXPECT_NEAR(s->rate.fingers[2].dip_flexion, -0.5, 1e-5);
  // Past the newest report: carried on along the rate.
  const std::int64_t later = 59 * kPeriod + 5'000'000;
  const auto p = filter.at(history, later);
  ASSERT_TRUE(p);
  EXPECT_NEAR(p->angle.thumb.ip_flexion, 0.1 - 0.5 * later * 1e-9, 1e-6);
  EXPECT_FALSE(filter.at(history, -1));
  EXPECT_FALSE(filter.at({}, t));
}

TEST(GloveRateFilter, SmoothingUsesTheReportsAfterTheFrame) {
  // A finger that starts to move: the filter alone lags behind the new
  // rate; with reports after t the smoothed rate at t is closer to it.
  GloveRateFilter filter;
  std::deque<GloveState> history;
  const auto angle = [](double t) { return t < 0.5 ? 0.0 : 2.0 * (t - 0.5); };
  for (int k = 0; k < 60; ++k) {
    const double t = k * kPeriod * 1e-9;
    anat::HandAngles h = ramp(0, angle(t), 0);
    history.push_back(filter.update(k * kPeriod, h));
  }
  const std::int64_t t = 45 * kPeriod;  // 0.6 s: moving at 2 rad/s for 0.1 s
  const GloveState& filtered = history[45];
  const auto smoothed = filter.at(history, t);
  ASSERT_TRUE(smoothed);
  EXPECT_LT(std::abs(smoothed->rate.fingers[0].mcp_flexion - 2.0),
            std::abs(filtered.rate.fingers[0].mcp_flexion - 2.0));
}

TEST(GloveRateFilter, AGapRestartsAndIsNotSmoothedAcross) {
  GloveRateFilter filter;
  std::deque<GloveState> history;
  history.push_back(filter.update(0, ramp(0, 0.0, 0)));
  history.push_back(filter.update(kPeriod, ramp(0, 0.0, 0)));
  // A second of silence, then the hand is elsewhere.
  const std::int64_t back = kPeriod + 1'000'000'000;
  const GloveState& restarted = filter.update(back, ramp(0, 1.0, 0));
  EXPECT_TRUE(restarted.restart);
  EXPECT_DOUBLE_EQ(restarted.angle.fingers[3].spread, 1.0);
  EXPECT_DOUBLE_EQ(restarted.rate.fingers[3].spread, 0.0);
  history.push_back(restarted);
  // Inside the gap: the value before it, held, with no rate.
  const auto in_gap = filter.at(history, kPeriod + 500'000'000);
  ASSERT_TRUE(in_gap);
  EXPECT_DOUBLE_EQ(in_gap->angle.fingers[3].spread, 0.0);
  EXPECT_DOUBLE_EQ(in_gap->rate.fingers[3].spread, 0.0);
}

}  // namespace
}  // namespace demtrack::fusion
