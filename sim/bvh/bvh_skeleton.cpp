#include "sim/bvh/bvh_skeleton.hpp"

#include <cmath>
#include <numbers>

namespace demtrack::sim::bvh {

namespace {

constexpr double kPi = std::numbers::pi;

Eigen::Quaterniond axis_rotation(int axis, double angle) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(angle, Eigen::Vector3d::Unit(axis)));
}

// The representative of `a` (mod 2π) nearest `ref`.
double nearest_turn(double a, double ref) {
  return a + 2 * kPi * std::round((ref - a) / (2 * kPi));
}

double rotation_distance(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return std::abs(a.angularDistance(b));
}

}  // namespace

const Eigen::Matrix3d& to_bvh() {
  static const Eigen::Matrix3d m = [] {
    Eigen::Matrix3d r;
    r << -1, 0, 0,  //
        0, 0, 1,    //
        0, 1, 0;
    return r;
  }();
  return m;
}

Eigen::Vector3d to_bvh(const Eigen::Vector3d& v) { return {-v.x(), v.z(), v.y()}; }
Eigen::Vector3d from_bvh(const Eigen::Vector3d& v) { return {-v.x(), v.z(), v.y()}; }

Eigen::Quaterniond to_bvh(const Eigen::Quaterniond& q) {
  // Conjugation by a proper rotation maps the axis and keeps the angle.
  const Eigen::Vector3d axis = to_bvh(Eigen::Vector3d(q.x(), q.y(), q.z()));
  return Eigen::Quaterniond(q.w(), axis.x(), axis.y(), axis.z());
}

Eigen::Quaterniond from_bvh(const Eigen::Quaterniond& q) {
  const Eigen::Vector3d axis = from_bvh(Eigen::Vector3d(q.x(), q.y(), q.z()));
  return Eigen::Quaterniond(q.w(), axis.x(), axis.y(), axis.z());
}

Eigen::Quaterniond from_euler(const EulerOrder& order, const Eigen::Vector3d& angles) {
  return axis_rotation(order[0], angles[0]) * axis_rotation(order[1], angles[1]) *
         axis_rotation(order[2], angles[2]);
}

Eigen::Vector3d to_euler(const EulerOrder& order, const Eigen::Quaterniond& q_in,
                         const Eigen::Vector3d& previous) {
  const Eigen::Quaterniond q = q_in.normalized();
  const Eigen::Vector3d e = q.toRotationMatrix().eulerAngles(order[0], order[1], order[2]);
  // Eigen gives one solution; the other Tait-Bryan solution is
  // (a0 + π, ±π − a1, a2 + π). Keep candidates that reproduce q, prefer the
  // middle angle within ±π/2, then the one nearest `previous`.
  std::array<Eigen::Vector3d, 3> candidates = {
      e, Eigen::Vector3d(e[0] + kPi, kPi - e[1], e[2] + kPi),
      Eigen::Vector3d(e[0] + kPi, -kPi - e[1], e[2] + kPi)};
  Eigen::Vector3d best = e;
  double best_score = INFINITY;
  for (Eigen::Vector3d c : candidates) {
    if (rotation_distance(from_euler(order, c), q) > 1e-6) continue;
    if (std::abs(c[1]) > kPi / 2 + 1e-12) continue;
    for (int i = 0; i < 3; ++i) c[i] = nearest_turn(c[i], previous[i]);
    const double score = (c - previous).squaredNorm();
    if (score < best_score) {
      best_score = score;
      best = c;
    }
  }
  if (!std::isfinite(best_score)) {
    for (int i = 0; i < 3; ++i) best[i] = nearest_turn(best[i], previous[i]);
  }
  return best;
}

std::vector<ExportJoint> export_hierarchy(const skel::Skeleton& s) {
  std::vector<ExportJoint> out;
  std::array<int, skel::kJointCount> index_of{};
  index_of.fill(-1);
  const auto is_tip = [](skel::JointIndex j) {
    if (j < skel::kBodyJointCount) return false;
    const auto h =
        static_cast<skel::HandJoint>((j - skel::kBodyJointCount) % skel::kHandJointCount);
    return h == skel::HandJoint::thumb_tip || h == skel::HandJoint::index_tip ||
           h == skel::HandJoint::middle_tip || h == skel::HandJoint::ring_tip ||
           h == skel::HandJoint::little_tip;
  };
  const auto is_palm = [](skel::JointIndex j) {
    return j >= skel::kBodyJointCount &&
           static_cast<skel::HandJoint>((j - skel::kBodyJointCount) % skel::kHandJointCount) ==
               skel::HandJoint::palm;
  };
  for (const skel::JointIndex j : s.kinematic_order()) {
    const skel::JointInfo& info = s.info(j);
    if (is_palm(j)) continue;
    if (is_tip(j)) {
      if (info.parent != skel::kNoParent && index_of[info.parent] >= 0) {
        ExportJoint& p = out[static_cast<std::size_t>(index_of[info.parent])];
        p.end_site = true;
        p.end_offset = to_bvh(info.rest_offset);
      }
      continue;
    }
    ExportJoint e;
    e.joint = j;
    e.parent = info.parent == skel::kNoParent ? -1 : index_of[info.parent];
    e.offset = e.parent < 0 ? Eigen::Vector3d::Zero() : to_bvh(info.rest_offset);
    index_of[j] = static_cast<int>(out.size());
    out.push_back(e);
  }
  // Joints nothing hangs from get an End Site along their bone.
  std::vector<bool> has_child(out.size(), false);
  for (const ExportJoint& e : out) {
    if (e.parent >= 0) has_child[static_cast<std::size_t>(e.parent)] = true;
  }
  for (std::size_t i = 0; i < out.size(); ++i) {
    if (has_child[i] || out[i].end_site) continue;
    const skel::JointInfo& info = s.info(out[i].joint);
    const double len = info.bone_length > 0 ? info.bone_length : 0.02;
    out[i].end_site = true;
    out[i].end_offset = to_bvh(info.bone_axis * len);
  }
  return out;
}

}  // namespace demtrack::sim::bvh
