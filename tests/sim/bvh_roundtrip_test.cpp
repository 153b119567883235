// BVH export → import: a simulated motion written as BVH and read back
// gives the same joint rotations and hips pose, to the printed digits; and
// the Euler conversions behind the channels are exact inverses.
#include <gtest/gtest.h>

#include <numbers>
#include <random>
#include <sstream>

#include "sim/bvh/bvh_export.hpp"
#include "sim/bvh/bvh_import.hpp"
#include "sim/bvh/bvh_skeleton.hpp"
#include "sim/motion/motion_library.hpp"

namespace demtrack::sim {
namespace {

constexpr double kPi = std::numbers::pi;

TEST(BvhEuler, AllOrdersInvertExactly) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> a(-kPi, kPi);
  std::uniform_real_distribution<double> mid(-kPi / 2 + 1e-3, kPi / 2 - 1e-3);
  const std::array<bvh::EulerOrder, 6> orders = {
      {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}}};
  for (const auto& o : orders) {
    for (int i = 0; i < 200; ++i) {
      const Eigen::Vector3d e(a(rng), mid(rng), a(rng));
      const Eigen::Quaterniond q = bvh::from_euler(o, e);
      const Eigen::Vector3d back = bvh::to_euler(o, q, e);
      EXPECT_LT((back - e).norm(), 1e-9) << o[0] << o[1] << o[2] << " " << e.transpose();
      EXPECT_LT(bvh::from_euler(o, back).angularDistance(q), 1e-12);
    }
    // Gimbal lock: the middle angle at ±π/2 still reproduces the rotation.
    const Eigen::Vector3d lock(0.3, kPi / 2, -0.2);
    const Eigen::Quaterniond q = bvh::from_euler(o, lock);
    EXPECT_LT(bvh::from_euler(o, bvh::to_euler(o, q)).angularDistance(q), 1e-7);
  }
}

TEST(BvhFrames, ConversionIsAProperRotation) {
  EXPECT_NEAR(bvh::to_bvh().determinant(), 1.0, 1e-15);
  const Eigen::Vector3d up(0, 0, 1);
  EXPECT_EQ(bvh::to_bvh(up), Eigen::Vector3d(0, 1, 0));  // Z up → Y up
  const Eigen::Quaterniond q(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()));
  const Eigen::Vector3d v(0.3, -1, 2);
  EXPECT_LT((bvh::to_bvh(q) * bvh::to_bvh(v) - bvh::to_bvh(q * v)).norm(), 1e-15);
  EXPECT_LT(bvh::from_bvh(bvh::to_bvh(q)).angularDistance(q), 1e-15);
}

struct RoundTrip : ::testing::TestWithParam<bool> {};

TEST_P(RoundTrip, RotationsAgreeToThePrintedDigits) {
  const bool xyz = GetParam();
  const skel::Skeleton s = skel::Skeleton::from_measurements({});
  const auto motion = make_session(11, 3.0);
  constexpr double kRate = 30;
  std::vector<BvhPose> poses;
  for (int k = 0; k <= 90; ++k) poses.push_back(bvh_pose(*motion, s, k / kRate));
  std::ostringstream text;
  BvhExportOptions o;
  o.rate_hz = kRate;
  o.xyz = xyz;
  std::string error;
  std::size_t last_done = 0;
  ASSERT_TRUE(write_bvh(text, s, poses, o, error, [&](std::size_t done, std::size_t) {
    last_done = done;
  })) << error;
  EXPECT_EQ(last_done, 91U);
  const std::string bvh = text.str();
  EXPECT_NE(bvh.find("ROOT hips\n"), std::string::npos);
  EXPECT_NE(bvh.find(xyz ? "Xrotation Yrotation Zrotation" : "Zrotation Xrotation Yrotation"),
            std::string::npos);

  BvhError perr;
  const auto file = parse_bvh(bvh, perr);
  ASSERT_TRUE(file) << perr.to_string();
  EXPECT_EQ(file->frames, 91U);
  EXPECT_NEAR(file->frame_time, 1 / kRate, 1e-9);
  EXPECT_EQ(file->joints.size(), bvh::export_hierarchy(s).size());
  const auto m = BvhMotion::create(*file, identity_joint_map(*file), s, {}, error);
  ASSERT_TRUE(m) << error;
  ASSERT_EQ(m->frames(), 91U);

  // 6 decimals of a degree: 1e-6° ≈ 1.7e-8 rad per angle, compounded
  // along the chain for local rotations derived from the globals.
  constexpr double kTolRad = 2e-6;
  double worst = 0;
  for (std::size_t k = 0; k < poses.size(); ++k) {
    for (const auto& e : bvh::export_hierarchy(s)) {
      if (e.parent < 0) continue;
      const double d = m->local(k, e.joint).angularDistance(poses[k].local[e.joint]);
      worst = std::max(worst, d);
      ASSERT_LT(d, kTolRad) << skel::joint_name(e.joint) << " frame " << k;
    }
    // The hips' world pose via the motion interface.
    const BvhPose back = bvh_pose(*m, s, static_cast<double>(k) / kRate);
    EXPECT_LT(back.hips_rotation.angularDistance(poses[k].hips_rotation), kTolRad);
    EXPECT_LT((back.hips_position - poses[k].hips_position).norm(), 2e-6);
  }
  EXPECT_GT(worst, 0.0);  // digits were really rounded (not a trivial pass)
}

INSTANTIATE_TEST_SUITE_P(Orders, RoundTrip, ::testing::Values(false, true));

TEST(BvhExport, ResamplesToTheRate) {
  const skel::Skeleton s = skel::Skeleton::from_measurements({});
  std::vector<BvhPose> poses(2);
  poses[0].t_ns = 0;
  poses[1].t_ns = 1'000'000'000;
  const skel::JointIndex elbow = skel::joint(skel::BodyJoint::right_forearm);
  poses[1].local[elbow] = Eigen::Quaterniond(Eigen::AngleAxisd(1.0, Eigen::Vector3d::UnitZ()));
  const BvhPose mid = interpolate(poses, 250'000'000);
  EXPECT_NEAR(mid.local[elbow].angularDistance(Eigen::Quaterniond::Identity()), 0.25, 1e-12);
  std::ostringstream text;
  std::string error;
  BvhExportOptions o;
  o.rate_hz = 10;
  ASSERT_TRUE(write_bvh(text, s, poses, o, error));
  EXPECT_NE(text.str().find("Frames: 11\nFrame Time: 0.100000000\n"), std::string::npos);
  // Going back in time is refused.
  std::swap(poses[0], poses[1]);
  EXPECT_FALSE(write_bvh(text, s, poses, o, error));
  EXPECT_EQ(error, "frame 1 goes back in time (0 ns after 1000000000 ns)");
}

}  // namespace
}  // namespace demtrack::sim
