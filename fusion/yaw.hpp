// The rotation about the vertical: the heading turns the fuser applies
// between earth frames, W and its segments.
#pragma once

#include <Eigen/Geometry>

namespace demtrack::fusion {

/// Rotation by `rad` about +z (up in ENU and in W), counter-clockwise seen
/// from above.
inline Eigen::Quaterniond yaw(double rad) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(rad, Eigen::Vector3d::UnitZ()));
}

}  // namespace demtrack::fusion
