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

namespace {
/// Between a and b (a.t_ns <= t_ns < b.t_ns, a.t_ns < b.t_ns).
BvhPose blend(const BvhPose& a, const BvhPose& b, std::int64_t t_ns);
}  // namespace

BvhPose interpolate(std::span<const BvhPose> poses, std::int64_t t_ns) {
  if (poses.empty()) return {};
  if (t_ns <= poses.front().t_ns) return poses.front();
  if (t_ns >= poses.back().t_ns) return poses.back();
  const auto it = std::upper_bound(poses.begin(), poses.end(), t_ns,
                                   [](std::int64_t t, const BvhPose& p) { return t < p.t_ns; });
  const BvhPose& b = *it;
  const BvhPose& a = *(it - 1);
  if (b.t_ns == a.t_ns) return b;
  return blend(a, b, t_ns);
}

namespace {

BvhPose blend(const BvhPose& a, const BvhPose& b, std::int64_t t_ns) {
  const double w = static_cast<double>(t_ns - a.t_ns) / static_cast<double>(b.t_ns - a.t_ns);
  BvhPose p;
  p.t_ns = t_ns;
  p.hips_rotation = a.hips_rotation.slerp(w, b.hips_rotation);
  p.hips_position = a.hips_position + w * (b.hips_position - a.hips_position);
  for (std::size_t j = 0; j < skel::kJointCount; ++j) p.local[j] = a.local[j].slerp(w, b.local[j]);
  return p;
}

}  // namespace

bool write_bvh(std::ostream& out, const skel::Skeleton& s, std::span<const BvhPose> poses,
               const BvhExportOptions& o, std::string& error,
               const std::function<void(std::size_t, std::size_t)>& progress) {
  if (poses.empty()) {
    error = "no frames to export";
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
  BvhWriter w(out, s, o, progress);
  if (!w.begin(poses.front().t_ns, poses.back().t_ns, error)) return false;
  for (const BvhPose& p : poses) {
    if (!w.add(p, error)) return false;
  }
  return w.finish(error);
}

BvhWriter::BvhWriter(std::ostream& out, const skel::Skeleton& s, const BvhExportOptions& o,
                     std::function<void(std::size_t, std::size_t)> progress)
    : out_(out), s_(s), o_(o), progress_(std::move(progress)) {}

bool BvhWriter::begin(std::int64_t first_ns, std::int64_t last_ns, std::string& error) {
  const BvhExportOptions& o = o_;
  if (!(o.rate_hz > 0) || !std::isfinite(o.rate_hz) || o.rate_hz > 1e6) {
    error = "rate must be a positive number of Hz";
    return false;
  }
  if (!(o.units_per_metre > 0) || !std::isfinite(o.units_per_metre)) {
    error = "units_per_metre must be positive";
    return false;
  }
  if (last_ns < first_ns) {
    error = "the last frame is before the first";
    return false;
  }
  order_ = o.xyz ? bvh::EulerOrder{0, 1, 2} : bvh::kZXY;
  const char* channels = o.xyz ? "Xrotation Yrotation Zrotation" : "Zrotation Xrotation Yrotation";
  joints_ = bvh::export_hierarchy(s_);
  const std::vector<bvh::ExportJoint>& joints = joints_;
  decimals_ = std::clamp(o.decimals, 0, 17);
  const int decimals = decimals_;
  std::ostringstream text;
  text << std::fixed << std::setprecision(decimals);

  // Hierarchy: depth-first in export order (parents before children; each
  // joint's children follow it in the order they appear).
  text << "HIERARCHY\n";
  std::vector<std::vector<std::size_t>> children(joints.size());
  for (std::size_t i = 0; i < joints.size(); ++i) {
    if (joints[i].parent >= 0) children[static_cast<std::size_t>(joints[i].parent)].push_back(i);
  }
  std::vector<std::size_t>& motion_order = motion_order_;  // the order channels appear in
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

  period_ns_ = 1e9 / o.rate_hz;
  t0_ = first_ns;
  const auto span = static_cast<double>(last_ns - t0_);
  frames_ = static_cast<std::size_t>(std::floor(span / period_ns_ + 1e-9)) + 1;
  text << "MOTION\nFrames: " << frames_ << "\n";
  text << std::setprecision(9) << "Frame Time: " << 1.0 / o.rate_hz << "\n"
       << std::setprecision(decimals);
  out_ << text.str();
  previous_.assign(joints.size(), Eigen::Vector3d::Zero());
  report_every_ = std::max<std::size_t>(1, frames_ / 100);
  text_ << std::fixed << std::setprecision(decimals);
  return true;
}

std::int64_t BvhWriter::frame_time(std::size_t k) const {
  return t0_ + static_cast<std::int64_t>(std::llround(static_cast<double>(k) * period_ns_));
}

bool BvhWriter::add(const BvhPose& p, std::string& error) {
  if (have_last_ && p.t_ns < last_.t_ns) {
    error = "a frame goes back in time (" + std::to_string(p.t_ns) + " ns after " +
            std::to_string(last_.t_ns) + " ns)";
    return false;
  }
  if (!have_last_) {
    // The first frame is the first pose itself (what interpolate() gives
    // at or before the first time).
    have_last_ = true;
    last_ = p;
    if (written_ < frames_) write_frame(p);
    return true;
  }
  // Every frame before this pose's time lies between the last pose and
  // this one (interpolate(): the pose after it is the first later one).
  while (written_ < frames_ && frame_time(written_) < p.t_ns) {
    write_frame(blend(last_, p, frame_time(written_)));
  }
  last_ = p;
  if (!out_) {
    error = "write failed";
    return false;
  }
  return true;
}

bool BvhWriter::finish(std::string& error) {
  // Frames at or after the last pose's time are the last pose.
  while (have_last_ && written_ < frames_) write_frame(last_);
  out_.flush();
  if (!out_) {
    error = "write failed";
    return false;
  }
  return true;
}

void BvhWriter::write_frame(const BvhPose& p) {
  const std::vector<bvh::ExportJoint>& joints = joints_;
  const std::vector<std::size_t>& motion_order = motion_order_;
  const BvhExportOptions& o = o_;
  const bvh::EulerOrder order = order_;
  std::vector<Eigen::Vector3d>& previous = previous_;
  std::ostringstream& text = text_;
  const std::size_t k = written_++;
  {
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
    out_ << text.str();
    text.str({});
    if (progress_ && (k % report_every_ == 0 || k + 1 == frames_)) progress_(k + 1, frames_);
  }
}

}  // namespace demtrack::sim
