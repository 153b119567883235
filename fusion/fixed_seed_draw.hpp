// Pseudo-random indices from a fixed seed (splitmix64), for robust fits
// that try random subsets of readings and must give the same result on
// every run.
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>

namespace demtrack::fusion {

class FixedSeedDraw {
 public:
  /// An index in [0, n); n > 0.
  std::size_t below(std::size_t n) {
    state_ += 0x9E3779B97F4A7C15ULL;
    std::uint64_t z = state_;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return static_cast<std::size_t>((z ^ (z >> 31)) % n);
  }

  /// K different indices in [0, n), in the order drawn; n >= K (fewer
  /// indices than K cannot be distinct: the draw would not end).
  template <std::size_t K>
  std::array<std::size_t, K> distinct(std::size_t n) {
    std::array<std::size_t, K> idx{};
    for (std::size_t k = 0; k < K; ++k) {
      const auto drawn = idx.begin() + static_cast<std::ptrdiff_t>(k);
      do {
        idx[k] = below(n);
      } while (std::find(idx.begin(), drawn, idx[k]) != drawn);
    }
    return idx;
  }

 private:
  std::uint64_t state_ = 0x5EED;
};

}  // namespace demtrack::fusion
