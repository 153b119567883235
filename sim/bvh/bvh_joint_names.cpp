#include "sim/bvh/bvh_joint_names.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <optional>
#include <string_view>

namespace demtrack::sim {

namespace {

using skel::HandJoint;
using skel::Side;

bool is_separator(char c) { return c == '_' || c == '.' || c == '-' || c == ' '; }

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

// Lower case, letters and digits only.
std::string squash(std::string_view s) {
  std::string out;
  for (const char c : s) {
    if (std::isalnum(static_cast<unsigned char>(c)))
      out += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  }
  return out;
}

void erase_all(std::string& s, std::string_view what) {
  for (auto p = s.find(what); p != std::string::npos; p = s.find(what)) s.erase(p, what.size());
}

// What a sided name means, before the family rules pick among them.
enum class Role : std::uint8_t { none, collar, shoulder, upper_arm, forearm, hand, finger };

struct Name {
  std::optional<Side> side;
  std::string stem;  // squashed, side removed
};

constexpr std::array<std::string_view, 6> kFingers = {"thumb", "index",  "middle",
                                                      "ring",  "little", "pinky"};

Role role_of(const std::string& stem) {
  if (stem == "collar" || stem == "clavicle") return Role::collar;
  if (stem == "shoulder") return Role::shoulder;
  if (stem == "arm" || stem == "upperarm" || stem == "humerus") return Role::upper_arm;
  if (stem == "forearm" || stem == "lowerarm" || stem == "elbow") return Role::forearm;
  if (stem == "hand" || stem == "wrist") return Role::hand;
  for (const std::string_view f : kFingers) {
    if (stem.starts_with(f)) return Role::finger;
  }
  return Role::none;
}

Name parse_name(std::string_view raw) {
  // Namespaces ("mixamorig:", "Armature|") and Mixamo's bare prefix.
  if (const auto p = raw.find_last_of(":|"); p != std::string_view::npos) raw.remove_prefix(p + 1);
  if (lower(raw.substr(0, 9)) == "mixamorig") raw.remove_prefix(9);
  while (!raw.empty() && is_separator(raw.front())) raw.remove_prefix(1);
  const std::string l = lower(raw);
  Name n;
  std::string_view rest = raw;
  const auto take = [&](Side s, std::string_view r) {
    n.side = s;
    rest = r;
  };
  if (l.starts_with("left")) {
    take(Side::left, raw.substr(4));
  } else if (l.starts_with("right")) {
    take(Side::right, raw.substr(5));
  } else if (l.size() > 4 && l.ends_with("left")) {
    take(Side::left, raw.substr(0, raw.size() - 4));
  } else if (l.size() > 5 && l.ends_with("right")) {
    take(Side::right, raw.substr(0, raw.size() - 5));
  } else if (l.size() > 2 && is_separator(l[l.size() - 2]) &&
             (l.back() == 'l' || l.back() == 'r')) {
    take(l.back() == 'l' ? Side::left : Side::right, raw.substr(0, raw.size() - 2));
  } else if (l.size() > 2 && is_separator(l[1]) && (l[0] == 'l' || l[0] == 'r')) {
    take(l[0] == 'l' ? Side::left : Side::right, raw.substr(2));
  } else if (raw.size() > 1 && (raw[0] == 'L' || raw[0] == 'R') &&
             std::isupper(static_cast<unsigned char>(raw[1]))) {
    take(raw[0] == 'L' ? Side::left : Side::right, raw.substr(1));  // LHipJoint, RThumb
  } else if (l.size() > 1 && (l[0] == 'l' || l[0] == 'r') &&
             role_of(squash(l.substr(1))) != Role::none) {
    take(l[0] == 'l' ? Side::left : Side::right, raw.substr(1));  // CMU's lhand
  }
  n.stem = squash(rest);
  if (n.side) {
    // "HandIndex1" (Mixamo), "IndexFinger1": the finger is what counts.
    for (const std::string_view f : kFingers) {
      if (n.stem.starts_with("hand") && n.stem.substr(4).starts_with(f)) n.stem.erase(0, 4);
    }
    erase_all(n.stem, "finger");
    if (n.stem.starts_with("pinky")) n.stem.replace(0, 5, "little");
  }
  return n;
}

// A finger stem ("index2", "thumbproximal") → our hand joint. Numbers
// count from the first joint that bends (Mixamo, CMU): 1 is the proximal
// phalanx of a finger, the metacarpal of the thumb, whose three joints
// are all numbered (as Unity names them Proximal/Intermediate/Distal).
std::optional<HandJoint> finger_joint(const std::string& stem) {
  static constexpr std::array<std::pair<std::string_view, HandJoint>, 5> kFirst = {{
      {"thumb", HandJoint::thumb_metacarpal},
      {"index", HandJoint::index_metacarpal},
      {"middle", HandJoint::middle_metacarpal},
      {"ring", HandJoint::ring_metacarpal},
      {"little", HandJoint::little_metacarpal},
  }};
  for (const auto& [finger, first] : kFirst) {
    if (!stem.starts_with(finger)) continue;
    const std::string part = stem.substr(finger.size());
    const bool thumb = finger == "thumb";
    // Offsets from the metacarpal: 0 metacarpal … 3 distal (fingers),
    // 0 metacarpal … 2 distal (thumb).
    int k = -1;
    if (part == "metacarpal" || part == "0") k = 0;
    if (part == "proximal" || part == "1") k = thumb ? 0 : 1;
    if (part == "intermediate" || part == "2") k = thumb ? 1 : 2;
    if (part == "distal" || part == "3") k = thumb ? 2 : 3;
    if (k < 0) return std::nullopt;  // tips (4) and bare "Thumb" drive nothing
    return static_cast<HandJoint>(static_cast<int>(first) + k);
  }
  return std::nullopt;
}

bool is_ancestor(const BvhFile& f, int a, int b) {  // a strictly above b
  for (int p = f.joints[static_cast<std::size_t>(b)].parent; p >= 0;
       p = f.joints[static_cast<std::size_t>(p)].parent) {
    if (p == a) return true;
  }
  return false;
}

}  // namespace

std::optional<skel::Side> bvh_joint_side(std::string_view name) { return parse_name(name).side; }

BvhAutoMap auto_joint_map(const BvhFile& file) {
  const std::size_t n = file.joints.size();
  std::array<int, skel::kJointCount> drives{};  // our joint → BVH joint, −1 none
  drives.fill(-1);
  std::vector<bool> used(n, false);
  const auto assign = [&](skel::JointIndex j, int b) {
    const int had = drives[j];
    if (had >= 0 && !is_ancestor(file, had, b)) return;  // the first, unless b is deeper
    if (had >= 0) used[static_cast<std::size_t>(had)] = false;
    drives[j] = b;
    used[static_cast<std::size_t>(b)] = true;
  };
  // Our own names first: they are exact.
  for (std::size_t b = 0; b < n; ++b) {
    for (std::size_t k = 0; k < skel::kJointCount; ++k) {
      const auto j = static_cast<skel::JointIndex>(k);
      if (file.joints[b].name == skel::joint_name(j) && drives[j] < 0) {
        drives[j] = static_cast<int>(b);
        used[b] = true;
      }
    }
  }
  std::vector<Name> names;
  names.reserve(n);
  std::array<bool, 2> has_collar{};
  for (const BvhJoint& j : file.joints) {
    names.push_back(parse_name(j.name));
    const Name& nm = names.back();
    if (nm.side && role_of(nm.stem) == Role::collar)
      has_collar[static_cast<std::size_t>(*nm.side)] = true;
  }
  using BJ = skel::BodyJoint;
  for (std::size_t b = 0; b < n; ++b) {
    if (used[b]) continue;
    const Name& nm = names[b];
    const int bi = static_cast<int>(b);
    if (!nm.side) {
      if ((nm.stem == "hips" || nm.stem == "hip" || nm.stem == "pelvis") &&
          drives[skel::joint(BJ::hips)] < 0)
        assign(skel::joint(BJ::hips), bi);
      continue;
    }
    const Side side = *nm.side;
    const bool left = side == Side::left;
    const auto body = [&](BJ l, BJ r) { assign(skel::joint(left ? l : r), bi); };
    switch (role_of(nm.stem)) {
      case Role::collar: body(BJ::left_shoulder, BJ::right_shoulder); break;
      case Role::shoulder:
        if (has_collar[static_cast<std::size_t>(side)]) {
          body(BJ::left_upper_arm, BJ::right_upper_arm);
        } else {
          body(BJ::left_shoulder, BJ::right_shoulder);
        }
        break;
      case Role::upper_arm: body(BJ::left_upper_arm, BJ::right_upper_arm); break;
      case Role::forearm: body(BJ::left_forearm, BJ::right_forearm); break;
      case Role::hand: assign(skel::joint(side, HandJoint::wrist), bi); break;
      case Role::finger:
        if (const auto f = finger_joint(nm.stem)) assign(skel::joint(side, *f), bi);
        break;
      case Role::none: break;
    }
  }
  // The trunk by structure.
  int& hips = drives[skel::joint(BJ::hips)];
  if (hips < 0 && n > 0) hips = 0;  // the root
  if (hips >= 0) used[static_cast<std::size_t>(hips)] = true;
  const auto top_of_arm = [&](BJ clavicle, BJ upper) {
    const int c = drives[skel::joint(clavicle)];
    return c >= 0 ? c : drives[skel::joint(upper)];
  };
  const int la = top_of_arm(BJ::left_shoulder, BJ::left_upper_arm);
  const int ra = top_of_arm(BJ::right_shoulder, BJ::right_upper_arm);
  int& chest = drives[skel::joint(BJ::chest)];
  if (chest < 0 && hips >= 0 && (la >= 0 || ra >= 0)) {
    // Where both arms branch off (the lowest common ancestor of their
    // tops), or one arm's parent.
    int c = file.joints[static_cast<std::size_t>(la >= 0 ? la : ra)].parent;
    if (la >= 0 && ra >= 0) {
      while (c >= 0 && !is_ancestor(file, c, ra))
        c = file.joints[static_cast<std::size_t>(c)].parent;
    }
    if (c >= 0 && c != hips && is_ancestor(file, hips, c) && !used[static_cast<std::size_t>(c)]) {
      chest = c;
      used[static_cast<std::size_t>(c)] = true;
    }
  }
  int& spine = drives[skel::joint(BJ::spine)];
  if (spine < 0 && chest >= 0) {
    int s = chest;
    while (s >= 0 && file.joints[static_cast<std::size_t>(s)].parent != hips)
      s = file.joints[static_cast<std::size_t>(s)].parent;
    if (s >= 0 && s != chest && !used[static_cast<std::size_t>(s)]) {
      spine = s;
      used[static_cast<std::size_t>(s)] = true;
    }
  }
  BvhAutoMap out;
  for (std::size_t k = 0; k < skel::kJointCount; ++k) {
    if (drives[k] >= 0)
      out.map[file.joints[static_cast<std::size_t>(drives[k])].name] =
          static_cast<skel::JointIndex>(k);
  }
  for (std::size_t b = 0; b < n; ++b) {
    if (!out.map.contains(file.joints[b].name)) out.unmapped.push_back(file.joints[b].name);
  }
  return out;
}

}  // namespace demtrack::sim
