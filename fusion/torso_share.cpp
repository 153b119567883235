#include "fusion/torso_share.hpp"

#include <cmath>

#include "fusion/dem.hpp"

namespace demtrack::fusion {

TorsoShare share_torso(const Eigen::Quaterniond& chest_world, const Eigen::Vector3d& chest_omega,
                       bool spine_untracked) {
  TorsoShare s;
  const Eigen::Quaterniond& c = chest_world;
  // The twist of C about +z (C = H · swing): its w and z, renormalised.
  const double n = std::hypot(c.w(), c.z());
  if (n > 1e-9) s.hips_local = Eigen::Quaterniond(c.w() / n, 0, 0, c.z() / n);
  // Else the chest lies exactly on its side: no heading to take, keep I.
  s.hips_omega = Eigen::Vector3d(0, 0, chest_omega.z());
  if (!spine_untracked) return s;
  const Eigen::Quaterniond rest = (s.hips_local.conjugate() * c).normalized();
  s.spine_local = dem::exp_rot(0.5 * dem::log_rot(rest)).normalized();
  s.spine_omega = 0.5 * (s.hips_local.conjugate() * (chest_omega - s.hips_omega));
  return s;
}

}  // namespace demtrack::fusion
