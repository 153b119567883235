// Least median of residuals (Rousseeuw's LMedS) over candidates solved
// from random minimal subsets, for the robust starts of the magnetometer
// fits: a fit through K readings drawn at random, scored by the median
// of every reading's residual, is right whenever the K readings were
// clean, however many others are not (up to half). The draws come from
// FixedSeedDraw, so the result is the same on every run.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <optional>
#include <vector>

#include "fusion/fixed_seed_draw.hpp"

namespace demtrack::fusion {

template <class Candidate>
struct LeastMedian {
  Candidate best;
  double median = 0;  ///< its median residual over the scored readings
};

/// Of `trials` candidates solve(indices) through K distinct indices in
/// [0, n) (nullopt: the subset determines none), the one whose median
/// residual(candidate, i) over every stride-th reading is least; the
/// stride keeps the scoring to about 400 readings. nullopt when no trial
/// gave a candidate. n >= K.
template <std::size_t K, class Candidate, class Solve, class Residual>
std::optional<LeastMedian<Candidate>> least_median(std::size_t n, std::size_t trials, Solve&& solve,
                                                   Residual&& residual) {
  const std::size_t stride = std::max<std::size_t>(1, n / 400);
  std::vector<double> r;
  r.reserve(n / stride + 1);
  FixedSeedDraw draw;
  std::optional<LeastMedian<Candidate>> out;
  for (std::size_t t = 0; t < trials; ++t) {
    const std::optional<Candidate> c = solve(draw.distinct<K>(n));
    if (!c) continue;
    r.clear();
    for (std::size_t i = 0; i < n; i += stride) r.push_back(residual(*c, i));
    const auto mid = r.begin() + static_cast<std::ptrdiff_t>(r.size() / 2);
    std::nth_element(r.begin(), mid, r.end());
    if (*mid < (out ? out->median : INFINITY)) out = LeastMedian<Candidate>{*c, *mid};
  }
  return out;
}

}  // namespace demtrack::fusion
