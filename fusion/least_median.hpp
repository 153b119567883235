// Least median of residuals (Rousseeuw's LMedS) over candidates solved
// from random minimal subsets, for the robust starts of the magnetometer
// fits: a fit through K readings drawn at random, scored by the median
// of every reading's residual, is right whenever the K readings were
// clean, however many others are not (up to half). The draws come from
// FixedSeedDraw, so the result is the same on every run. LeastQuantile
// scores by another quantile too (a fit through blocks of readings).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <optional>
#include <vector>

#include "fusion/fixed_seed_draw.hpp"

namespace demtrack::fusion {

/// Scores candidate fits by one quantile of their residuals over every
/// stride-th of n readings (the stride keeps the scoring to about 400
/// readings) and remembers the least score so far. A candidate is given
/// up as soon as it can no longer beat that least score, which most do
/// part of the way; the scores kept are the same as scoring every
/// candidate in full.
class LeastQuantile {
 public:
  /// quantile in [0, 1]: 0.5 scores by the median. n > 0.
  LeastQuantile(std::size_t n, double quantile)
      : n_(n),
        stride_(std::max<std::size_t>(1, n / 400)),
        scored_((n + stride_ - 1) / stride_),
        rank_(std::min(scored_ - 1, static_cast<std::size_t>(std::clamp(quantile, 0.0, 1.0) *
                                                             static_cast<double>(scored_)))) {
    r_.reserve(scored_);
  }

  /// Whether the candidate whose residual for reading i is residual(i)
  /// scores below the least score so far; if so, its score becomes it.
  template <class Residual>
  bool improves(Residual&& residual) {
    // Better exactly when more than rank_ residuals lie below the best.
    r_.clear();
    std::size_t below = 0;
    for (std::size_t i = 0; i < n_ && below + (scored_ - r_.size()) > rank_; i += stride_) {
      r_.push_back(residual(i));
      if (r_.back() < best_) ++below;
    }
    if (below <= rank_) return false;
    const auto at = r_.begin() + static_cast<std::ptrdiff_t>(rank_);
    std::nth_element(r_.begin(), at, r_.end());
    best_ = *at;
    return true;
  }
  /// The least score so far (infinite before any candidate).
  double best() const { return best_; }

 private:
  std::size_t n_, stride_, scored_, rank_;
  std::vector<double> r_;
  double best_ = INFINITY;
};

template <class Candidate>
struct LeastMedian {
  Candidate best;
  double median = 0;  ///< its median residual over the scored readings
};

/// Of `trials` candidates solve(indices) through K distinct indices in
/// [0, n) (nullopt: the subset determines none), the one whose median
/// residual(candidate, i) over every stride-th reading is least (see
/// LeastQuantile). nullopt when no trial gave a candidate. n >= K.
template <std::size_t K, class Candidate, class Solve, class Residual>
std::optional<LeastMedian<Candidate>> least_median(std::size_t n, std::size_t trials, Solve&& solve,
                                                   Residual&& residual) {
  LeastQuantile score(n, 0.5);
  FixedSeedDraw draw;
  std::optional<LeastMedian<Candidate>> out;
  for (std::size_t t = 0; t < trials; ++t) {
    const std::optional<Candidate> c = solve(draw.distinct<K>(n));
    if (!c) continue;
    if (score.improves([&](std::size_t i) { return residual(*c, i); }))
      out = LeastMedian<Candidate>{*c, score.best()};
  }
  return out;
}

}  // namespace demtrack::fusion
