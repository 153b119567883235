// Synthetic BVH texts for the retargeting tests: one canonical arm-and-
// trunk skeleton written under each naming family's joint names, in one
// of the rest poses exporters use, with seeded channel values.
#pragma once

#include <Eigen/Geometry>
#include <algorithm>
#include <functional>
#include <map>
#include <numbers>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "fusion/dem.hpp"
#include "sim/bvh/bvh_import.hpp"

namespace demtrack::sim::test {

/// Canonical roles (each family names the ones it has).
enum class Role {
  hips,
  lower_back,  // the hips' child on the way to the chest
  mid_back,    // between that and the chest (absent in short trunks)
  chest,       // where the arms branch off
  neck,
  l_leg,
  r_leg,
  l_collar,
  l_upper,
  l_fore,
  l_wrist0,  // CMU's zero-length LeftWrist above lhand
  l_hand,
  l_thumb1,
  l_thumb2,
  l_thumb3,
  l_index1,
  l_index2,
  l_index3,
  r_collar,
  r_upper,
  r_fore,
  r_wrist0,
  r_hand,
  r_thumb1,
  r_thumb2,
  r_thumb3,
  r_index1,
  r_index2,
  r_index3,
};

enum class Rest { t_pose, arms_down, along_x };

using Naming = std::map<Role, std::string>;

struct Canonical {
  Role role;
  std::optional<Role> parent;
  Eigen::Vector3d offset;  // T-pose, BVH frame (+X the character's left, +Y up), cm
};

inline const std::vector<Canonical>& canonical() {
  using R = Role;
  using V = Eigen::Vector3d;
  static const std::vector<Canonical> c = {
      {R::hips, {}, V(0, 95, 0)},
      {R::l_leg, R::hips, V(9, -5, 0)},
      {R::r_leg, R::hips, V(-9, -5, 0)},
      {R::lower_back, R::hips, V(0, 10, 0)},
      {R::mid_back, R::lower_back, V(0, 12, 0)},
      {R::chest, R::mid_back, V(0, 12, 0)},
      {R::neck, R::chest, V(0, 20, 0)},
      {R::l_collar, R::chest, V(3, 18, 0)},
      {R::l_upper, R::l_collar, V(15, 0, 0)},
      {R::l_fore, R::l_upper, V(30, 0, 0)},
      {R::l_wrist0, R::l_fore, V(25, 0, 0)},
      {R::l_hand, R::l_wrist0, V(0, 0, 0)},
      {R::l_thumb1, R::l_hand, V(2, 0, 3)},
      {R::l_thumb2, R::l_thumb1, V(3, 0, 2)},
      {R::l_thumb3, R::l_thumb2, V(3, 0, 1)},
      {R::l_index1, R::l_hand, V(9, 0, 2)},
      {R::l_index2, R::l_index1, V(4, 0, 0)},
      {R::l_index3, R::l_index2, V(3, 0, 0)},
      {R::r_collar, R::chest, V(-3, 18, 0)},
      {R::r_upper, R::r_collar, V(-15, 0, 0)},
      {R::r_fore, R::r_upper, V(-30, 0, 0)},
      {R::r_wrist0, R::r_fore, V(-25, 0, 0)},
      {R::r_hand, R::r_wrist0, V(0, 0, 0)},
      {R::r_thumb1, R::r_hand, V(-2, 0, 3)},
      {R::r_thumb2, R::r_thumb1, V(-3, 0, 2)},
      {R::r_thumb3, R::r_thumb2, V(-3, 0, 1)},
      {R::r_index1, R::r_hand, V(-9, 0, 2)},
      {R::r_index2, R::r_index1, V(-4, 0, 0)},
      {R::r_index3, R::r_index2, V(-3, 0, 0)},
  };
  return c;
}

inline bool in_left_arm(Role r) { return r >= Role::l_upper && r <= Role::l_index3; }
inline bool in_right_arm(Role r) { return r >= Role::r_upper && r <= Role::r_index3; }

/// The offset of a role in a rest pose: arms down turns the arms below
/// the collar to hang (−Y); bones-along-X (Bandai's) lays the trunk, neck
/// and collars along +X and turns the legs' and the shoulders' spread to
/// another axis, as that exporter's per-joint frames do.
inline Eigen::Vector3d rest_offset(const Canonical& c, Rest rest) {
  const Eigen::Vector3d& o = c.offset;
  if (rest == Rest::arms_down) {
    if (in_left_arm(c.role)) return Eigen::Vector3d(0, -o.x(), o.z());
    if (in_right_arm(c.role)) return Eigen::Vector3d(0, o.x(), o.z());
  }
  if (rest == Rest::along_x) {
    // Up (Y) becomes +X; the hips' and chest's lateral X becomes −Y / +Z.
    if (c.role == Role::hips) return o;
    if (c.role == Role::l_leg || c.role == Role::r_leg) return Eigen::Vector3d(o.y(), -o.x(), 0);
    if (c.role == Role::l_collar || c.role == Role::r_collar)
      return Eigen::Vector3d(o.y(), 0, o.x());
    if (!in_left_arm(c.role) && !in_right_arm(c.role)) return Eigen::Vector3d(o.y(), 0, o.z());
  }
  return o;
}

struct Clip {
  std::string text;
  std::vector<std::string> joints;  // the written joints, file order
};

/// A BVH with the roles `names` has (others are left out, their children
/// hang from the nearest written ancestor with the offsets summed), 6
/// channels on the root and `channels` (3 or 6) elsewhere in ZXY order,
/// and `frames` frames: frame 0 all zero (the rest pose) unless
/// `value(frame, joint, channel)` (deg, cm) says otherwise.
inline Clip make_clip(const Naming& names, Rest rest, std::size_t frames, double frame_time,
                      const std::function<double(std::size_t, std::size_t, std::size_t)>& value,
                      int channels = 3) {
  const auto& all = canonical();
  // Written parent of each role: the nearest named ancestor.
  std::map<Role, std::optional<Role>> parent;
  std::map<Role, Eigen::Vector3d> offset;
  for (const Canonical& c : all) {
    if (!names.contains(c.role)) continue;
    Eigen::Vector3d off = rest_offset(c, rest);
    std::optional<Role> p = c.parent;
    while (p && !names.contains(*p)) {
      const auto it =
          std::find_if(all.begin(), all.end(), [&](const Canonical& x) { return x.role == *p; });
      off += rest_offset(*it, rest);
      p = it->parent;
    }
    parent[c.role] = p;
    offset[c.role] = off;
  }
  Clip clip;
  std::ostringstream h;
  std::vector<std::size_t> nch;
  h << "HIERARCHY\n";
  const std::function<void(Role, int)> emit = [&](Role r, int depth) {
    const std::string pad(static_cast<std::size_t>(depth), '\t');
    const bool root = !parent[r];
    h << pad << (root ? "ROOT " : "JOINT ") << names.at(r) << "\n" << pad << "{\n";
    const Eigen::Vector3d& o = offset[r];
    h << pad << "\tOFFSET " << o.x() << " " << o.y() << " " << o.z() << "\n";
    const int n = root ? 6 : channels;
    h << pad << "\tCHANNELS " << n << (n == 6 ? " Xposition Yposition Zposition" : "")
      << " Zrotation Xrotation Yrotation\n";
    clip.joints.push_back(names.at(r));
    nch.push_back(static_cast<std::size_t>(n));
    bool child = false;
    for (const Canonical& c : all) {
      if (names.contains(c.role) && parent[c.role] == r) {
        emit(c.role, depth + 1);
        child = true;
      }
    }
    if (!child)
      h << pad << "\tEnd Site\n" << pad << "\t{\n" << pad << "\t\tOFFSET 0 0 0\n" << pad << "\t}\n";
    h << pad << "}\n";
  };
  for (const Canonical& c : all) {
    if (names.contains(c.role) && !parent[c.role]) emit(c.role, 0);
  }
  h << "MOTION\nFrames: " << frames << "\nFrame Time: " << frame_time << "\n";
  h.precision(17);
  for (std::size_t k = 0; k < frames; ++k) {
    for (std::size_t j = 0; j < nch.size(); ++j) {
      for (std::size_t ch = 0; ch < nch[j]; ++ch) {
        // Position channels hold the offset (the root's: its height,
        // plus the value: only the root moves).
        double v = value(k, j, ch);
        if (nch[j] == 6 && ch < 3) {
          if (j != 0) v = 0;
          const auto it = std::find_if(offset.begin(), offset.end(), [&](const auto& e) {
            return names.at(e.first) == clip.joints[j];
          });
          v += it->second[static_cast<int>(ch)];
        }
        h << v << ' ';
      }
    }
    h << '\n';
  }
  clip.text = h.str();
  return clip;
}

/// Global positions (BVH frame, file units) of every joint in frame k.
inline std::vector<Eigen::Vector3d> global_positions(const BvhFile& f, std::size_t k) {
  std::vector<Eigen::Quaterniond> r;
  std::vector<Eigen::Vector3d> p;
  bvh_globals(f, k, r, p);
  return p;
}

/// Finite differences at 1 kHz of a rotation over [t0, t1) (s): the
/// largest change of angular acceleration from one millisecond to the
/// next over the largest angular acceleration — small for a C² motion,
/// above 1 where the velocity jumps.
template <typename Rotation>
double acceleration_jump_ratio(const Rotation& at, double t0, double t1) {
  constexpr double h = 1e-3;
  std::vector<Eigen::Vector3d> w;
  for (int k = 0; t0 + k * h < t1; ++k) {
    const double t = t0 + k * h;
    w.push_back(dem::log_rot(at(t + h) * at(t).conjugate()) / h);
  }
  double largest = 0, jump = 0;
  Eigen::Vector3d prev_a = Eigen::Vector3d::Zero();
  for (std::size_t i = 1; i < w.size(); ++i) {
    const Eigen::Vector3d a = (w[i] - w[i - 1]) / h;
    largest = std::max(largest, a.norm());
    if (i > 1) jump = std::max(jump, (a - prev_a).norm());
    prev_a = a;
  }
  return jump / largest;
}

}  // namespace demtrack::sim::test
