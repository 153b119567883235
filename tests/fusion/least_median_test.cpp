// least_median: a line through two points, scored by the median residual,
// finds the line that 60 of 100 points lie on while 40 lie anywhere; a
// least-squares line through all of them would not.
#include "fusion/least_median.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstddef>
#include <optional>
#include <vector>

namespace demtrack::fusion {
namespace {

struct Line {
  double slope, intercept;
};

struct Points {
  std::vector<double> x, y;
};

// y = 2x + 1 on every point but each fifth and second-of-five (40 %), which
// lie on a steep line far off it.
Points points() {
  Points p;
  for (int i = 0; i < 100; ++i) {
    const double x = 0.1 * i;
    const bool outlier = i % 5 == 0 || i % 5 == 2;
    p.x.push_back(x);
    p.y.push_back(outlier ? -7.0 * x + 30.0 : 2.0 * x + 1.0);
  }
  return p;
}

std::optional<Line> through(const Points& p, const std::array<std::size_t, 2>& idx) {
  const double dx = p.x[idx[1]] - p.x[idx[0]];
  if (dx == 0) return std::nullopt;
  const double slope = (p.y[idx[1]] - p.y[idx[0]]) / dx;
  return Line{slope, p.y[idx[0]] - slope * p.x[idx[0]]};
}

double residual(const Points& p, const Line& l, std::size_t i) {
  return std::abs(p.y[i] - (l.slope * p.x[i] + l.intercept));
}

TEST(LeastMedian, FindsTheLineTheMajorityLiesOn) {
  const Points p = points();
  const auto best = least_median<2, Line>(
      p.x.size(), 50, [&](const auto& idx) { return through(p, idx); },
      [&](const Line& l, std::size_t i) { return residual(p, l, i); });
  ASSERT_TRUE(best);
  EXPECT_NEAR(best->best.slope, 2.0, 1e-9);
  EXPECT_NEAR(best->best.intercept, 1.0, 1e-9);
  EXPECT_NEAR(best->median, 0.0, 1e-9);  // more than half the points lie on it
}

TEST(LeastMedian, NoCandidateFromAnyTrialGivesNothing) {
  const auto none = least_median<2, Line>(
      10, 20, [](const auto&) { return std::optional<Line>{}; },
      [](const Line&, std::size_t) { return 0.0; });
  EXPECT_FALSE(none);
}

}  // namespace
}  // namespace demtrack::fusion
