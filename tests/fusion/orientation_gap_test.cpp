// A lost sample during a fast, accelerating swing, from a tracker that
// sends its own increments (delta_q): the filter integrates
// the gap from the rates on both sides of it. With the newest rate alone,
// one lost sample of a swing speeding up by 30 000 °/s² (a forearm flung
// out: 1500 °/s within 50 ms) turns the orientation by the rate's change
// over the gap times the gap.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "fusion/orientation_filter.hpp"
#include "tests/fusion/orientation_synthetic.hpp"

namespace demtrack::fusion {
namespace {

using testing::kDeg;
using testing::SyntheticImu;

constexpr double kTs = 0.01;  // 100 Hz

struct Swing {
  double error_deg = 0;  // orientation error right after the lost sample
};

// At rest, then a swing about one axis at angular acceleration alpha;
// sample `lost` of the swing never reaches the filter. Each sample carries
// the device's exact increment (Xsens DeltaQ) and the rate at its time.
Swing swing(int lost) {
  OrientationFilter f(kTs);
  SyntheticImu imu(Eigen::Quaterniond::Identity(), kTs);
  for (int i = 0; i < 300; ++i) {
    const auto s = imu.step(Eigen::Vector3d::Zero());
    f.update_dt(kTs, s.gyro, s.acc);
  }
  const Eigen::Vector3d axis = Eigen::Vector3d(0.3, 1.0, 0.2).normalized();
  const double alpha = 30000.0 * kDeg;  // rad/s²
  Eigen::Quaterniond before = imu.truth();
  double dt = kTs;
  Swing out;
  for (int i = 1; i <= 8; ++i) {
    // The rate at the sample is the rate at its end; the step's mean rate
    // is half a period earlier (the synthetic IMU turns at the given rate
    // over the whole step, so give it the mean and report the end rate).
    const Eigen::Vector3d mean = axis * alpha * kTs * (i - 0.5);
    const auto s = imu.step(mean);
    const Eigen::Vector3d gyro = axis * alpha * kTs * i;
    const Eigen::Quaterniond dq = (before.conjugate() * s.truth).normalized();
    before = s.truth;
    if (i == lost) {
      dt += kTs;
      continue;
    }
    f.update_dt(dt, gyro, s.acc, nullptr, &dq);
    if (i == lost + 1) {
      out.error_deg = f.orientation_6d().angularDistance(s.truth) / kDeg;
    }
    dt = kTs;
  }
  return out;
}

TEST(OrientationFilterGap, ALostSampleOfAFastSwingIsIntegratedFromBothSidesOfTheGap) {
  // The newest rate alone (the sample after the gap) would turn the lost
  // period 1.5 periods' worth of rate change too far: 30 000 °/s² × 1.5 ×
  // (10 ms)² = 4.5°. Interpolated from both sides, a steadily changing
  // rate about one axis is integrated exactly.
  EXPECT_LT(swing(5).error_deg, 0.05);
}

}  // namespace
}  // namespace demtrack::fusion
