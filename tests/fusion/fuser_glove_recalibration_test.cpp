// A glove calibration that changes while the glove streams (the fit at the
// end of a calibration step, a file loaded) changes the angles at once
// but must not reach the Agent as motion: the fuser filters the kept
// reports again with the new mapping, so the finger's rate stays that of
// a still finger instead of the step's hundreds of °/s.
#include <gtest/gtest.h>

#include <cmath>

#include "fusion/fuser.hpp"

namespace demtrack::fusion {
namespace {

using skel::HandJoint;
using skel::Side;

constexpr std::int64_t kPeriod = 13'333'333;  // a 75 Hz glove

GloveSample still_hand(std::int64_t t_ns) {
  GloveSample s;
  s.device_id = "glove-l";
  s.hand = Hand::left;
  s.host_ns = t_ns;
  s.set(GloveSensor::index_near, 0, 0.5);
  return s;
}

// The left index MCP's flexion angle and rate magnitude in a frame.
struct Seen {
  double angle_rad, rate_rad_s;
};
Seen index_mcp(const Frame& f) {
  const JointState& j = f.joints[skel::joint(Side::left, HandJoint::index_proximal)];
  return {Eigen::AngleAxisd(j.local.real).angle(), j.twist.ang.norm()};
}

TEST(FuserGloveRecalibration, ANewMappingMovesTheAngleButIsNoMotion) {
  FuserConfig config;
  config.gloves.push_back({"glove-l", Side::left});
  Fuser fuser(config);
  std::int64_t t = 1'000'000'000;
  for (int k = 0; k < 75; ++k, t += kPeriod) fuser.push(still_hand(t));
  const Seen before = index_mcp(fuser.frame_at(t - kPeriod));
  EXPECT_LT(before.rate_rad_s, 1e-6);

  // A fit whose open and fist poses put 0.5 at a different angle than
  // the uncalibrated map does.
  GloveSample open = still_hand(t), fist = still_hand(t);
  open.set(GloveSensor::index_near, 0, 0.45);
  fist.set(GloveSensor::index_near, 0, 0.75);
  GloveCalibration& c = fuser.glove_calibration(Side::left);
  c.capture(HandCalibrationPose::open, open);
  c.capture(HandCalibrationPose::fist, fist);
  ASSERT_FALSE(c.fit());

  double largest_rate = 0;
  Seen after{};
  for (int k = 0; k < 10; ++k, t += kPeriod) {
    fuser.push(still_hand(t));
    after = index_mcp(fuser.frame_at(t - kPeriod / 2));
    largest_rate = std::max(largest_rate, after.rate_rad_s);
  }
  // The angle moved by several degrees (the new mapping) ...
  EXPECT_GT(std::abs(after.angle_rad - before.angle_rad), 0.1);
  // ... with no rate at all: every kept report now reads the same.
  EXPECT_LT(largest_rate, 1e-6) << "rad/s";
}

}  // namespace
}  // namespace demtrack::fusion
