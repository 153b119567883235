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
  const std::int64_t t = 39 * kPeriod;  // 0.52 s: moving at 2 rad/s for 20 ms
  const GloveState& filtered = history[39];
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

TEST(GloveRateFilter, AStillFingerIsQuietAndAStartIsFollowed) {
  // A finger held still for 2 s, then flexing at 3 rad/s: with one model
  // at the agile density the still finger's rate would be its noise; the
  // steady model quiets it, and the agile one takes over within a few
  // reports when the finger starts.
  GloveRateFilterParams one_model;
  one_model.steady_accel_psd = one_model.agile_accel_psd;
  one_model.fast_accel_psd = one_model.agile_accel_psd;
  GloveRateFilter both, agile_only(one_model);
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0.0, one_model.angle_noise);
  constexpr double kRate = 3.0;  // rad/s
  const auto angle = [](double t) { return t < 2.0 ? 0.3 : 0.3 + kRate * (t - 2.0); };
  constexpr std::size_t kMiddleMcp = 4 + 4;  // the thumb's four angles, the index's, then this
  double still_both = 0, still_agile = 0, most_agile_at_start = 0;
  int still_n = 0;
  for (int k = 0; k < 180; ++k) {
    const double t = k * kPeriod * 1e-9;
    anat::HandAngles z = ramp(0, angle(t), 0);
    z.fingers[1].mcp_flexion += noise(rng);
    const GloveState& a = both.update(k * kPeriod, z);
    const GloveState& b = agile_only.update(k * kPeriod, z);
    if (t > 0.5 && t < 2.0) {
      still_both += std::pow(a.rate.fingers[1].mcp_flexion, 2);
      still_agile += std::pow(b.rate.fingers[1].mcp_flexion, 2);
      ++still_n;
      EXPECT_LT(a.agile[kMiddleMcp], 0.5) << "t " << t;
    }
    if (t >= 2.0 && t < 2.1)
      most_agile_at_start = std::max(most_agile_at_start, a.agile[kMiddleMcp]);
    if (t > 2.25) {  // after the start's overshoot
      EXPECT_NEAR(a.rate.fingers[1].mcp_flexion, kRate, 0.1 * kRate) << "t " << t;
    }
  }
  EXPECT_GT(most_agile_at_start, 0.9);
  const double quiet = std::sqrt(still_both / still_n), noisy = std::sqrt(still_agile / still_n);
  EXPECT_LT(quiet, noisy / 3) << "still finger: " << quiet << " vs " << noisy << " rad/s";
}

TEST(GloveRateFilter, AFastModelFollowsTapsAndLeavesAStillFingerQuiet) {
  // A finger still for 2 s, then tapping at 4 Hz (±0.4 rad, peaks of
  // 10 rad/s): the fast model follows the taps' turns, which the agile
  // density alone lags (a filter whose fast model has the agile density
  // is the two-model filter), and the ladder steady ↔ agile ↔ fast keeps
  // the still finger as quiet as the two-model filter does.
  GloveRateFilterParams two_models;
  two_models.fast_accel_psd = two_models.agile_accel_psd;
  GloveRateFilter three, two(two_models);
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 0.003);
  constexpr double kTwoPiF = 2 * M_PI * 4.0;
  double tap3 = 0, tap2 = 0, still3 = 0, still2 = 0;
  int taps = 0, stills = 0;
  for (int k = 0; k < 375; ++k) {
    const double t = k * kPeriod * 1e-9;
    const bool tapping = t >= 2.0;
    const double angle = tapping ? 0.5 + 0.4 * std::sin(kTwoPiF * (t - 2.0)) : 0.5;
    const double rate = tapping ? 0.4 * kTwoPiF * std::cos(kTwoPiF * (t - 2.0)) : 0.0;
    anat::HandAngles z = ramp(0, 0.5, 0);
    z.fingers[1].mcp_flexion = angle + noise(rng);
    const double r3 = three.update(k * kPeriod, z).rate.fingers[1].mcp_flexion;
    const double r2 = two.update(k * kPeriod, z).rate.fingers[1].mcp_flexion;
    if (t > 0.5 && t < 2.0) {
      still3 += r3 * r3;
      still2 += r2 * r2;
      ++stills;
    }
    if (t > 2.5) {
      tap3 += (r3 - rate) * (r3 - rate);
      tap2 += (r2 - rate) * (r2 - rate);
      ++taps;
    }
  }
  const double tap_err3 = std::sqrt(tap3 / taps), tap_err2 = std::sqrt(tap2 / taps);
  EXPECT_LT(tap_err3, 0.7 * tap_err2) << tap_err3 << " vs " << tap_err2 << " rad/s";
  EXPECT_LT(std::sqrt(still3 / stills), 1.2 * std::sqrt(still2 / stills));
}

TEST(GloveRateFilter, ANoisierAngleIsTrustedLess) {
  // Two still fingers with the same noise on their readings; the filter
  // is told the second's angle is 5× noisier (a steep stretch of its
  // calibration curve): its rate must be quieter than the first's, which
  // is filtered with the fixed angle noise.
  GloveRateFilter filter;
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 0.02);
  std::array<double, kHandAngleCount> sigma{};
  constexpr std::size_t kMiddleMcp = 8;  // the thumb's four angles, the index's, then this
  sigma[kMiddleMcp] = 0.02;
  double trusted = 0, distrusted = 0;
  for (int k = 0; k < 300; ++k) {
    anat::HandAngles z = ramp(0.4, 0, 0);
    z.fingers[0].mcp_flexion += noise(rng);
    z.fingers[1].mcp_flexion += noise(rng);
    const GloveState& s = filter.update(k * kPeriod, z, &sigma);
    if (k < 75) continue;
    trusted += std::pow(s.rate.fingers[0].mcp_flexion, 2);
    distrusted += std::pow(s.rate.fingers[1].mcp_flexion, 2);
  }
  EXPECT_LT(std::sqrt(distrusted), std::sqrt(trusted) / 2);
}

}  // namespace
}  // namespace demtrack::fusion
