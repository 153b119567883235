// The frame the output benchmarks encode and send: every joint at a
// random rotation (seeded, so every run encodes the same values) with its
// rest offset, valid and with a random angular velocity.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <random>

#include "fusion/dem.hpp"
#include "fusion/frame.hpp"
#include "fusion/skeleton.hpp"

namespace demtrack::bench {

inline fusion::Frame bench_frame(const skel::Skeleton& s, std::int64_t t_ns = 123'456'789) {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(-1, 1);
  fusion::Frame f;
  f.t_ns = t_ns;
  for (std::size_t j = 0; j < skel::kJointCount; ++j) {
    const Eigen::Quaterniond q(
        Eigen::AngleAxisd(u(rng), Eigen::Vector3d(u(rng), u(rng), 1).normalized()));
    auto& js = f.joints[j];
    js.local =
        dem::from_rotation_translation(q, s.info(static_cast<skel::JointIndex>(j)).rest_offset);
    js.pose = dem::log(js.local);
    js.world = js.local;
    js.twist.ang = Eigen::Vector3d(u(rng), u(rng), u(rng));
    js.flags.orientation_valid = true;
  }
  return f;
}

}  // namespace demtrack::bench
