#include "fusion/orientation_heading_median.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace demtrack::fusion {
namespace {

double wrap(double a) { return std::remainder(a, 2.0 * std::numbers::pi); }

}  // namespace

void HeadingMedian::reset() { sorted_.clear(); }

double HeadingMedian::add(double heading_rad) {
  if (sorted_.empty()) reference_ = heading_rad;
  if (sorted_.size() < kMaxHeadings) {
    // Relative to the first heading: the headings of one window lie close
    // together, so the offsets do not straddle ±π the way the angles may.
    const double offset = wrap(heading_rad - reference_);
    sorted_.insert(std::upper_bound(sorted_.begin(), sorted_.end(), offset), offset);
  }
  const std::size_t n = sorted_.size();
  const double median = n % 2 == 1 ? sorted_[n / 2] : 0.5 * (sorted_[n / 2 - 1] + sorted_[n / 2]);
  return wrap(reference_ + median);
}

}  // namespace demtrack::fusion
