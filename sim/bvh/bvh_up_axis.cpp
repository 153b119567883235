#include "sim/bvh/bvh_up_axis.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <vector>

namespace demtrack::sim {
namespace {

BvhUp along(int axis, bool negative) {
  Eigen::Vector3d up = Eigen::Vector3d::Zero();
  up[axis] = negative ? -1.0 : 1.0;
  BvhUp out;
  out.axis = std::string(negative ? "-" : "+") + static_cast<char>('X' + axis);
  if (axis == 1 && negative) {
    // Upside down: half a turn about X (FromTwoVectors' axis is arbitrary).
    out.to_y_up = Eigen::Quaterniond(0, 1, 0, 0);  // w, x, y, z
  } else {
    out.to_y_up = Eigen::Quaterniond::FromTwoVectors(up, Eigen::Vector3d::UnitY());
  }
  return out;
}

}  // namespace

BvhUp detect_bvh_up(const BvhFile& f, std::size_t lower, std::size_t upper, std::size_t samples) {
  if (f.frames == 0 || lower >= f.joints.size() || upper >= f.joints.size() || samples == 0) {
    return {};
  }
  const std::size_t n = std::min(samples, f.frames);
  std::vector<Eigen::Quaterniond> rotation;
  std::vector<Eigen::Vector3d> position;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  std::size_t used = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t k = n == 1 ? 0 : i * (f.frames - 1) / (n - 1);
    bvh_globals(f, k, rotation, position);
    const Eigen::Vector3d d = position[upper] - position[lower];
    const double len = d.norm();
    if (!(len > 0) || !std::isfinite(len)) continue;
    sum += d / len;
    ++used;
  }
  if (used == 0) return {};
  const Eigen::Vector3d mean = sum / static_cast<double>(used);
  int axis = 0;
  mean.cwiseAbs().maxCoeff(&axis);
  constexpr double kAgreement = 0.5;  // |mean of unit directions|
  constexpr double kNearAxis = 0.82;  // cos 35°
  if (mean.norm() < kAgreement || std::abs(mean[axis]) < kNearAxis * mean.norm()) return {};
  // Z-up is what exporters write besides Y-up; a spine along X all clip
  // long is an actor lying (or bones laid along X with no root turn to
  // stand them up), which the rest alignment handles as it is.
  if (axis != 2) return {};
  return along(axis, mean[axis] < 0);
}

std::optional<BvhUp> named_bvh_up(const std::string& axis) {
  std::string a;
  for (const char c : axis) a += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  bool negative = false;
  if (!a.empty() && (a.front() == '+' || a.front() == '-')) {
    negative = a.front() == '-';
    a.erase(0, 1);
  }
  if (a == "y") return along(1, negative);
  if (a == "z") return along(2, negative);
  return std::nullopt;
}

}  // namespace demtrack::sim
