// libFuzzer target: BVH parsing, joint maps (parsed, and found from the
// names and hierarchy), and the motion built from a parsed file — rest-
// pose alignment, the scale from the hips height, the spline — on
// arbitrary text. Besides "no crash, no sanitizer report,
// no huge allocation" (BvhLimits are tightened so a hostile header cannot
// ask for much), it checks that every pose the motion gives is finite.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>
#include <utility>

#include "sim/bvh/bvh_import.hpp"
#include "sim/bvh/bvh_joint_names.hpp"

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
  const sim::BvhAutoMap found = sim::auto_joint_map(*file);
  if (found.map.size() + found.unmapped.size() != file->joints.size()) std::abort();
  sim::BvhImportOptions scaled;  // as `demtrack sim --motion` imports
  scaled.metres_per_unit = std::nullopt;
  scaled.start_at_origin = true;
  const std::pair<const sim::BvhJointMap*, const sim::BvhImportOptions*> imports[] = {
      {&found.map, &scaled}, {nullptr, nullptr}};
  const sim::BvhJointMap identity = sim::identity_joint_map(*file);
  const sim::BvhImportOptions plain;
  for (auto [map, options] : imports) {
    if (!map) {
      map = &identity;
      options = &plain;
    }
    std::string why;
    const auto motion = sim::BvhMotion::create(*file, *map, skeleton, *options, why);
    if (!motion) continue;
    if (!(motion->metres_per_unit() > 0) || !std::isfinite(motion->metres_per_unit())) std::abort();
    for (const double t : {0.0, motion->duration() * 0.37, motion->duration(), 1e300}) {
      const sim::BodyPose p = motion->pose(skeleton, t);
      for (const auto& q : p.local) {
        if (!std::isfinite(q.w()) || !std::isfinite(q.x())) std::abort();
      }
      if (!std::isfinite(p.root.real.w()) || !std::isfinite(p.root.dual.w())) std::abort();
      const sim::BodyAngles a = motion->angles(t);
      if (!a.root_position.allFinite()) std::abort();
    }
  }
  return 0;
}
