// The first heading as the median of the headings measured while it
// forms, not their mean.
//
// The filter's first heading (and its heading again after a hard-iron
// fit) is formed from tau_mag seconds of magnetometer headings. A field the
// disturbance detector cannot see — one from the side that leaves the
// norm and the dip as they were, a tool brought near for a second or two —
// moves a mean by its share of the window times its size (2 s of 15° in
// 9 s: 3°), and what the heading is then, the calibration's poses take
// for good. The median moves by at most the spread of the undisturbed
// headings while less than half of the window is disturbed. The headings
// are measured in the filter's 6D frame, which only the gyro moves, so
// they stay comparable over the window.
//
// The price: before a hard-iron fit, the iron turns the measured heading
// differently in each pose, and a mean over the poses of the window was
// the better first heading for the plans with no magnetometer step (on
// the seven mocap clips, two-pose 3.30° with a mean, 3.68° with the
// median; standard 5.84° and 6.26°). The default plan's first heading
// that counts is formed after its fit, and there the median is better.
#pragma once

#include <cstddef>
#include <vector>

namespace demtrack::fusion {

class HeadingMedian {
 public:
  /// Forgets every heading (a new first heading starts).
  void reset();
  /// Adds a measured heading (rad, any branch) and returns the median of
  /// all since reset(), wrapped to (−π, π]. After `kMaxHeadings` headings
  /// further ones are not kept (the window is over long before at any
  /// sample rate the filter runs).
  double add(double heading_rad);
  std::size_t size() const { return sorted_.size(); }

  static constexpr std::size_t kMaxHeadings = 16384;

 private:
  double reference_ = 0.0;      // the first heading: the others are kept relative to it
  std::vector<double> sorted_;  // offsets from reference_, rad, ascending
};

}  // namespace demtrack::fusion
