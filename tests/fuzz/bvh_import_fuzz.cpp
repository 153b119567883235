// libFuzzer target: BVH parsing, joint maps and the motion built from a
// parsed file, on arbitrary text. Besides "no crash, no sanitizer report,
// no huge allocation" (BvhLimits are tightened so a hostile header cannot
// ask for much), it checks that every pose the motion gives is finite.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "sim/bvh/bvh_import.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace demtrack;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  sim::BvhError error;
  (void)sim::parse_joint_map(text, error);
  sim::BvhLimits limits;
  limits.max_values = 1 << 16;
  limits.max_joints = 512;
  const auto file = sim::parse_bvh(text, error, limits);
  if (!file) return 0;
  static const skel::Skeleton skeleton = skel::Skeleton::from_measurements({});
  std::string why;
  const auto motion =
      sim::BvhMotion::create(*file, sim::identity_joint_map(*file), skeleton, {}, why);
  if (!motion) return 0;
  for (const double t : {0.0, motion->duration() * 0.37, motion->duration(), 1e300}) {
    const sim::BodyPose p = motion->pose(skeleton, t);
    for (const auto& q : p.local) {
      if (!std::isfinite(q.w()) || !std::isfinite(q.x())) std::abort();
    }
    if (!std::isfinite(p.root.real.w()) || !std::isfinite(p.root.dual.w())) std::abort();
  }
  return 0;
}
