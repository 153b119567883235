// FixedSeedDraw: indices in range, distinct draws really distinct, and the
// same sequence on every run (the robust fits' results depend on it).
#include "fusion/fixed_seed_draw.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstddef>
#include <set>
#include <vector>

namespace demtrack::fusion {
namespace {

TEST(FixedSeedDraw, BelowStaysInRangeAndReachesEveryIndex) {
  FixedSeedDraw draw;
  std::vector<int> hits(7, 0);
  for (int i = 0; i < 700; ++i) {
    const std::size_t k = draw.below(7);
    ASSERT_LT(k, 7U);
    ++hits[k];
  }
  EXPECT_GT(*std::min_element(hits.begin(), hits.end()), 50);
}

TEST(FixedSeedDraw, DistinctGivesDifferentIndicesEvenWhenNIsK) {
  FixedSeedDraw draw;
  for (int t = 0; t < 200; ++t) {
    const auto idx = draw.distinct<6>(t % 2 == 0 ? 6 : 9);
    const std::set<std::size_t> unique(idx.begin(), idx.end());
    EXPECT_EQ(unique.size(), 6U);
    EXPECT_LT(*unique.rbegin(), t % 2 == 0 ? 6U : 9U);
  }
}

TEST(FixedSeedDraw, TheSameSequenceFromEveryNewDraw) {
  FixedSeedDraw a, b;
  for (int t = 0; t < 50; ++t) EXPECT_EQ(a.distinct<4>(1000), b.distinct<4>(1000));
}

}  // namespace
}  // namespace demtrack::fusion
