// The untracked trunk from a chest tracker: the hips take the chest's
// heading, the lumbar spine and the chest share the rest equally.
#include "fusion/torso_share.hpp"

#include <gtest/gtest.h>

#include "fusion/dem.hpp"

namespace demtrack::fusion {
namespace {

using Eigen::AngleAxisd;
using Eigen::Quaterniond;
using Eigen::Vector3d;

double angle_between(const Quaterniond& a, const Quaterniond& b) {
  return dem::log_rot(a.conjugate() * b).norm();
}

TEST(TorsoShare, TheHipsTakeTheHeadingTheSpineHalfTheRest) {
  // Turned 100° to the left on the spot, bent 30° forward, twisted 20°.
  const Quaterniond heading(AngleAxisd(1.745, Vector3d::UnitZ()));
  const Quaterniond bend = Quaterniond(AngleAxisd(0.52, Vector3d::UnitX())) *
                           Quaterniond(AngleAxisd(0.35, Vector3d::UnitY()));
  const Quaterniond chest = heading * bend;
  const TorsoShare s = share_torso(chest, Vector3d(0.1, 0.2, 0.5), true);
  // The hips' rotation is about the vertical only, and chest = hips · spine · spine.
  EXPECT_NEAR(s.hips_local.x(), 0.0, 1e-12);
  EXPECT_NEAR(s.hips_local.y(), 0.0, 1e-12);
  EXPECT_LT(angle_between(s.hips_local * s.spine_local * s.spine_local, chest), 1e-9);
  // The swing part has no heading of its own left: rest = H⁻¹ C has no z twist.
  const Quaterniond rest = s.hips_local.conjugate() * chest;
  EXPECT_NEAR(rest.z(), 0.0, 1e-12);
  // Rates: the vertical part to the hips, half the rest to the spine.
  EXPECT_TRUE(s.hips_omega.isApprox(Vector3d(0, 0, 0.5)));
  EXPECT_TRUE(s.spine_omega.isApprox(0.5 * (s.hips_local.conjugate() * Vector3d(0.1, 0.2, 0))));
}

TEST(TorsoShare, APureTurnLeavesTheSpineAtRest) {
  const Quaterniond turn(AngleAxisd(-2.5, Vector3d::UnitZ()));
  const TorsoShare s = share_torso(turn, Vector3d::Zero(), true);
  EXPECT_LT(angle_between(s.hips_local, turn), 1e-12);
  EXPECT_LT(angle_between(s.spine_local, Quaterniond::Identity()), 1e-12);
}

TEST(TorsoShare, ATrackedSpineKeepsItsOwnRotation) {
  const Quaterniond spine = Quaterniond(AngleAxisd(0.7, Vector3d::UnitZ())) *
                            Quaterniond(AngleAxisd(0.3, Vector3d::UnitX()));
  const TorsoShare s = share_torso(spine, Vector3d::Zero(), false);
  EXPECT_LT(angle_between(s.hips_local, Quaterniond(AngleAxisd(0.7, Vector3d::UnitZ()))), 1e-9);
  EXPECT_TRUE(s.spine_local.coeffs().isApprox(Quaterniond::Identity().coeffs()));
}

TEST(TorsoShare, AChestOnItsSideHasNoHeadingToGive) {
  // A half turn about a horizontal axis: w = z = 0, no twist about z.
  const Quaterniond flipped(AngleAxisd(3.14159265358979323846, Vector3d::UnitX()));
  const TorsoShare s = share_torso(flipped, Vector3d::Zero(), true);
  EXPECT_TRUE(s.hips_local.coeffs().allFinite());
  EXPECT_TRUE(s.spine_local.coeffs().allFinite());
  EXPECT_LT(angle_between(s.hips_local * s.spine_local * s.spine_local, flipped), 1e-9);
}

}  // namespace
}  // namespace demtrack::fusion
