#include "sim/bvh/bvh_export.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <numbers>
#include <sstream>

#include "fusion/dem.hpp"
#include "sim/bvh/bvh_skeleton.hpp"

namespace demtrack::sim {

namespace {

constexpr double kDeg = 180.0 / std::numbers::pi;

bool finite(const std::array<double, 6>& a) {
  return std::all_of(a.begin(), a.end(), [](double v) { return std::isfinite(v); });
}

constexpr double kOriginTolerance = 1e-9;  // m

void indent(std::ostream& out, int depth) {
  for (int i = 0; i < depth; ++i) out << '\t';
}

}  // namespace

BvhPose bvh_pose(const fusion::Frame& f) {
  BvhPose p;
  p.t_ns = f.t_ns;
  for (std::size_t j = 0; j < skel::kJointCount; ++j) p.local[j] = f.joints[j].local.real;
  const auto& hips = f.joints[skel::joint(skel::BodyJoint::hips)].world;
  p.hips_rotation = hips.real;
  p.hips_position = dem::translation(hips);
  return p;
}

std::optional<BvhPose> bvh_pose(const mcap::FrameRecord& f, const skel::Skeleton& s,
                                std::string& error) {
  BvhPose p;
  p.t_ns = f.t_ns;
  for (const mcap::JointState& js : f.joints) {
    const auto j = s.find(js.name);
    if (!j) continue;
    if (!finite(js.pose)) {
      error = "frame at " + std::to_string(f.t_ns) + " ns: joint '" + js.name +
              "' has a non-finite pose";
      return std::nullopt;
    }
    dem::Dem e;
    e.rot = Eigen::Vector3d(js.pose[0], js.pose[1], js.pose[2]);
    e.lin = Eigen::Vector3d(js.pose[3], js.pose[4], js.pose[5]);
    const dem::DualQuat sigma = dem::exp(e);
    if (*j == skel::joint(skel::BodyJoint::hips)) {
      p.hips_rotation = sigma.real;
      p.hips_position = dem::translation(sigma);
      // Recordings made before the frames stood the hips at the body's
      // standing height have them at the world origin, in the floor.
      if (p.hips_position.norm() < kOriginTolerance) {
        p.hips_position = Eigen::Vector3d(0.0, 0.0, skel::standing_hips_height(s.measurements()));
      }
    } else {
      p.local[*j] = sigma.real;
    }
  }
  return p;
}

BvhPose bvh_pose(const Motion& m, const skel::Skeleton& s, double t) {
  const BodyPose bp = m.pose(s, t);
  BvhPose p;
  p.t_ns = static_cast<std::int64_t>(std::llround(t * 1e9));
  p.local = bp.local;
  const skel::JointIndex hips = skel::joint(skel::BodyJoint::hips);
  const dem::DualQuat world =
      bp.root * dem::from_rotation_translation(bp.local[hips], s.info(hips).rest_offset);
  p.hips_rotation = world.real;
  p.hips_position = dem::translation(world);
  return p;
}

BvhPose interpolate(std::span<const BvhPose> poses, std::int64_t t_ns) {
  if (poses.empty()) return {};
  if (t_ns <= poses.front().t_ns) return poses.front();
  if (t_ns >= poses.back().t_ns) return poses.back();
  const auto it = std::upper_bound(poses.begin(), poses.end(), t_ns,
                                   [](std::int64_t t, const BvhPose& p) { return t < p.t_ns; });
  const BvhPose& b = *it;
  const BvhPose& a = *(it - 1);
  if (b.t_ns == a.t_ns) return b;
  const double w = static_cast<double>(t_ns - a.t_ns) / static_cast<double>(b.t_ns - a.t_ns);
  BvhPose p;
  p.t_ns = t_ns;
  p.hips_rotation = a.hips_rotation.slerp(w, b.hips_rotation);
  p.hips_position = a.hips_position + w * (b.hips_position - a.hips_position);
  for (std::size_t j = 0; j < skel::kJointCount; ++j) p.local[j] = a.local[j].slerp(w, b.local[j]);
  return p;
}

bool write_bvh(std::ostream& out, const skel::Skeleton& s, std::span<const BvhPose> poses,
               const BvhExportOptions& o, std::string& error,
               const std::function<void(std::size_t, std::size_t)>& progress) {
  if (poses.empty()) {
    error = "no frames to export";
    return false;
  }
  if (!(o.rate_hz > 0) || !std::isfinite(o.rate_hz) || o.rate_hz > 1e6) {
    error = "rate must be a positive number of Hz";
    return false;
  }
  if (!(o.units_per_metre > 0) || !std::isfinite(o.units_per_metre)) {
    error = "units_per_metre must be positive";
    return false;
  }
  for (std::size_t i = 1; i < poses.size(); ++i) {
    if (poses[i].t_ns < poses[i - 1].t_ns) {
      error = "frame " + std::to_string(i) + " goes back in time (" +
              std::to_string(poses[i].t_ns) + " ns after " + std::to_string(poses[i - 1].t_ns) +
              " ns)";
      return false;
    }
  }
  const bvh::EulerOrder order = o.xyz ? bvh::EulerOrder{0, 1, 2} : bvh::kZXY;
  const char* channels = o.xyz ? "Xrotation Yrotation Zrotation" : "Zrotation Xrotation Yrotation";
  const std::vector<bvh::ExportJoint> joints = bvh::export_hierarchy(s);
  const int decimals = std::clamp(o.decimals, 0, 17);
  std::ostringstream text;
  text << std::fixed << std::setprecision(decimals);

  // Hierarchy: depth-first in export order (parents before children; each
  // joint's children follow it in the order they appear).
  text << "HIERARCHY\n";
  std::vector<std::vector<std::size_t>> children(joints.size());
  for (std::size_t i = 0; i < joints.size(); ++i) {
    if (joints[i].parent >= 0) children[static_cast<std::size_t>(joints[i].parent)].push_back(i);
  }
  std::vector<std::size_t> motion_order;  // the order channels appear in
  const std::function<void(std::size_t, int)> emit = [&](std::size_t i, int depth) {
    const bvh::ExportJoint& e = joints[i];
    indent(text, depth);
    text << (e.parent < 0 ? "ROOT " : "JOINT ") << skel::joint_name(e.joint) << "\n";
    indent(text, depth);
    text << "{\n";
    const Eigen::Vector3d off = e.offset * o.units_per_metre;
    indent(text, depth + 1);
    text << "OFFSET " << off.x() << " " << off.y() << " " << off.z() << "\n";
    indent(text, depth + 1);
    if (e.parent < 0) {
      text << "CHANNELS 6 Xposition Yposition Zposition " << channels << "\n";
    } else {
      text << "CHANNELS 3 " << channels << "\n";
    }
    motion_order.push_back(i);
    for (const std::size_t c : children[i]) emit(c, depth + 1);
    if (e.end_site) {
      const Eigen::Vector3d end = e.end_offset * o.units_per_metre;
      indent(text, depth + 1);
      text << "End Site\n";
      indent(text, depth + 1);
      text << "{\n";
      indent(text, depth + 2);
      text << "OFFSET " << end.x() << " " << end.y() << " " << end.z() << "\n";
      indent(text, depth + 1);
      text << "}\n";
    }
    indent(text, depth);
    text << "}\n";
  };
  for (std::size_t i = 0; i < joints.size(); ++i) {
    if (joints[i].parent < 0) emit(i, 0);
  }

  const double period_ns = 1e9 / o.rate_hz;
  const std::int64_t t0 = poses.front().t_ns;
  const auto span = static_cast<double>(poses.back().t_ns - t0);
  const std::size_t frames = static_cast<std::size_t>(std::floor(span / period_ns + 1e-9)) + 1;
  text << "MOTION\nFrames: " << frames << "\n";
  text << std::setprecision(9) << "Frame Time: " << 1.0 / o.rate_hz << "\n"
       << std::setprecision(decimals);
  out << text.str();
  text.str({});

  std::vector<Eigen::Vector3d> previous(joints.size(), Eigen::Vector3d::Zero());
  const std::size_t report_every = std::max<std::size_t>(1, frames / 100);
  for (std::size_t k = 0; k < frames; ++k) {
    const auto t = t0 + static_cast<std::int64_t>(std::llround(static_cast<double>(k) * period_ns));
    const BvhPose p = interpolate(poses, t);
    for (std::size_t n = 0; n < motion_order.size(); ++n) {
      const std::size_t i = motion_order[n];
      const bvh::ExportJoint& e = joints[i];
      Eigen::Quaterniond q = p.local[e.joint];
      if (e.parent < 0) {
        const Eigen::Vector3d pos = bvh::to_bvh(p.hips_position) * o.units_per_metre;
        text << pos.x() << " " << pos.y() << " " << pos.z() << " ";
        q = p.hips_rotation;
      }
      const Eigen::Vector3d a = bvh::to_euler(order, bvh::to_bvh(q), previous[i]);
      previous[i] = a;
      text << a[0] * kDeg << " " << a[1] * kDeg << " " << a[2] * kDeg;
      text << (n + 1 == motion_order.size() ? "\n" : " ");
    }
    out << text.str();
    text.str({});
    if (progress && (k % report_every == 0 || k + 1 == frames)) progress(k + 1, frames);
  }
  out.flush();
  if (!out) {
    error = "write failed";
    return false;
  }
  return true;
}

}  // namespace demtrack::sim
