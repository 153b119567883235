#include "sim/bvh/bvh_import.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <initializer_list>
#include <numbers>
#include <optional>
#include <set>
#include <system_error>

#include "fusion/anatomy.hpp"
#include "fusion/dem.hpp"
#include "sim/bvh/arm_retarget.hpp"
#include "sim/bvh/bvh_joint_names.hpp"
#include "sim/bvh/bvh_skeleton.hpp"
#include "sim/bvh/bvh_up_axis.hpp"

namespace demtrack::sim {

namespace {

constexpr double kRad = std::numbers::pi / 180.0;

bool is_space(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v';
}

// Whitespace-separated tokens with the line each starts on.
class Tokens {
 public:
  explicit Tokens(std::string_view text) : text_(text) {}

  // The next token ("" at the end).
  std::string_view next() {
    skip();
    const std::size_t start = pos_;
    // At the end, errors point at the last line that had anything.
    if (pos_ < text_.size()) token_line_ = line_;
    while (pos_ < text_.size() && !is_space(text_[pos_])) ++pos_;
    return text_.substr(start, pos_ - start);
  }
  std::string_view peek() {
    const std::size_t p = pos_;
    const int l = line_;
    const std::string_view t = next();
    pos_ = p;
    line_ = l;
    return t;
  }
  // The rest of the current line, trimmed (for "Frame Time:" and names with spaces).
  std::string_view rest_of_line() {
    while (pos_ < text_.size() && (text_[pos_] == ' ' || text_[pos_] == '\t')) ++pos_;
    const std::size_t start = pos_;
    token_line_ = line_;
    while (pos_ < text_.size() && text_[pos_] != '\n') ++pos_;
    std::size_t end = pos_;
    while (end > start && is_space(text_[end - 1])) --end;
    return text_.substr(start, end - start);
  }
  int line() const { return token_line_; }
  bool at_end() {
    skip();
    return pos_ >= text_.size();
  }

 private:
  void skip() {
    while (pos_ < text_.size() && is_space(text_[pos_])) {
      if (text_[pos_] == '\n') ++line_;
      ++pos_;
    }
  }
  std::string_view text_;
  std::size_t pos_ = 0;
  int line_ = 1;
  int token_line_ = 1;
};

std::optional<double> to_number(std::string_view t) {
  if (!t.empty() && t.front() == '+') t.remove_prefix(1);
  double v = 0;
  const auto r = std::from_chars(t.data(), t.data() + t.size(), v);
  if (t.empty() || r.ec != std::errc{} || r.ptr != t.data() + t.size() || !std::isfinite(v))
    return std::nullopt;
  return v;
}

std::optional<BvhChannel> to_channel(std::string_view t) {
  static constexpr std::array<std::string_view, 6> kNames = {"Xposition", "Yposition", "Zposition",
                                                             "Xrotation", "Yrotation", "Zrotation"};
  for (std::size_t i = 0; i < kNames.size(); ++i) {
    if (t == kNames[i]) return static_cast<BvhChannel>(i);
  }
  return std::nullopt;
}

struct Parser {
  Tokens tok;
  BvhError& error;
  const BvhLimits& limits;
  BvhFile file;

  bool fail(std::string message, int line = -1) {
    error.line = line < 0 ? tok.line() : line;
    error.message = std::move(message);
    return false;
  }

  bool expect(std::string_view want) {
    const std::string_view t = tok.next();
    if (t != want) {
      return fail("expected '" + std::string(want) + "', found " +
                  (t.empty() ? std::string("the end of the file") : "'" + std::string(t) + "'"));
    }
    return true;
  }

  bool vector3(Eigen::Vector3d& v, std::string_view what) {
    for (int i = 0; i < 3; ++i) {
      const std::string_view t = tok.next();
      const auto n = to_number(t);
      if (!n) {
        return fail(std::string(what) + ": expected a finite number, found " +
                    (t.empty() ? std::string("the end of the file") : "'" + std::string(t) + "'"));
      }
      v[i] = *n;
    }
    return true;
  }

  // After "ROOT"/"JOINT": name { OFFSET … CHANNELS … children }.
  bool joint(int parent, std::size_t depth) {
    if (depth > limits.max_depth)
      return fail("joints nested deeper than " + std::to_string(limits.max_depth));
    if (file.joints.size() >= limits.max_joints)
      return fail("more than " + std::to_string(limits.max_joints) + " joints");
    BvhJoint j;
    j.parent = parent;
    std::string_view name = tok.rest_of_line();
    j.line = tok.line();
    const bool brace = name.ends_with('{');  // "JOINT name {" on one line
    if (brace) name.remove_suffix(1);
    while (!name.empty() && is_space(name.back())) name.remove_suffix(1);
    if (name.empty()) return fail("joint without a name");
    j.name = std::string(name);
    for (const BvhJoint& other : file.joints) {
      if (other.name == j.name)
        return fail("joint '" + j.name + "' declared twice (first on line " +
                    std::to_string(other.line) + ")");
    }
    if (!brace && !expect("{")) return false;
    if (!expect("OFFSET")) return false;
    if (!vector3(j.offset, "OFFSET of '" + j.name + "'")) return false;
    if (!expect("CHANNELS")) return false;
    const std::string_view count_text = tok.next();
    const auto count = to_number(count_text);
    if (!count || *count < 0 || *count > 6 || *count != std::floor(*count))
      return fail("CHANNELS of '" + j.name + "': expected a count 0…6, found '" +
                  std::string(count_text) + "'");
    std::set<BvhChannel> seen;
    for (int i = 0; i < static_cast<int>(*count); ++i) {
      const std::string_view t = tok.next();
      const auto c = to_channel(t);
      if (!c)
        return fail("CHANNELS of '" + j.name + "': unknown channel '" + std::string(t) +
                    "' (Xposition … Zrotation)");
      if (!seen.insert(*c).second)
        return fail("CHANNELS of '" + j.name + "': '" + std::string(t) + "' twice");
      j.channels.push_back(*c);
    }
    j.first_channel = file.channel_count;
    file.channel_count += j.channels.size();
    const int self = static_cast<int>(file.joints.size());
    file.joints.push_back(std::move(j));
    for (;;) {
      const std::string_view t = tok.next();
      if (t == "}") return true;
      if (t == "JOINT") {
        if (!joint(self, depth + 1)) return false;
      } else if (t == "End") {
        if (!expect("Site")) return false;
        BvhJoint& me = file.joints[static_cast<std::size_t>(self)];
        if (me.has_end_site) return fail("'" + me.name + "' has two End Sites");
        if (!expect("{") || !expect("OFFSET")) return false;
        Eigen::Vector3d end;
        if (!vector3(end, "End Site OFFSET of '" + me.name + "'")) return false;
        if (!expect("}")) return false;
        file.joints[static_cast<std::size_t>(self)].has_end_site = true;
        file.joints[static_cast<std::size_t>(self)].end_offset = end;
      } else {
        return fail("in joint '" + file.joints[static_cast<std::size_t>(self)].name +
                    "': expected JOINT, End Site or '}', found " +
                    (t.empty() ? std::string("the end of the file") : "'" + std::string(t) + "'"));
      }
    }
  }

  bool run() {
    if (!expect("HIERARCHY")) return false;
    for (;;) {
      const std::string_view t = tok.next();
      if (t == "ROOT") {
        if (!joint(-1, 0)) return false;
      } else if (t == "MOTION") {
        break;
      } else {
        return fail("expected ROOT or MOTION, found " +
                    (t.empty() ? std::string("the end of the file") : "'" + std::string(t) + "'"));
      }
    }
    if (file.joints.empty()) return fail("HIERARCHY without a ROOT");
    if (!expect("Frames:")) return false;
    const std::string_view ft = tok.next();
    const auto frames = to_number(ft);
    if (!frames || *frames < 0 || *frames != std::floor(*frames) || *frames > 1e12)
      return fail("Frames: expected a count, found '" + std::string(ft) + "'");
    file.frames = static_cast<std::size_t>(*frames);
    if (!expect("Frame") || !expect("Time:")) return false;
    const std::string_view dt_text = tok.next();
    const auto dt = to_number(dt_text);
    if (!dt || *dt <= 0 || *dt > 3600)
      return fail("Frame Time: expected a positive number of seconds, found '" +
                  std::string(dt_text) + "'");
    file.frame_time = *dt;
    if (file.channel_count != 0 && file.frames > limits.max_values / file.channel_count)
      return fail(std::to_string(file.frames) + " frames of " + std::to_string(file.channel_count) +
                  " channels: more than " + std::to_string(limits.max_values) + " values");
    const std::size_t total = file.frames * file.channel_count;
    file.values.reserve(std::min<std::size_t>(total, 1 << 20));  // grows with what is there
    for (std::size_t i = 0; i < total; ++i) {
      const std::string_view t = tok.next();
      if (t.empty())
        return fail("MOTION: the file ends after " + std::to_string(i / file.channel_count) +
                    " of " + std::to_string(file.frames) + " frames");
      const auto v = to_number(t);
      if (!v)
        return fail("frame " + std::to_string(i / file.channel_count) + ", channel " +
                    std::to_string(i % file.channel_count) + ": expected a finite number, found '" +
                    std::string(t) + "'");
      file.values.push_back(*v);
    }
    if (!tok.at_end()) {
      const std::string_view t = tok.next();
      return fail("more values than " + std::to_string(file.frames) + " frames (found '" +
                  std::string(t) + "')");
    }
    return true;
  }
};

}  // namespace

std::string BvhError::to_string() const {
  return line > 0 ? "line " + std::to_string(line) + ": " + message : message;
}

int BvhFile::find(std::string_view name) const {
  for (std::size_t i = 0; i < joints.size(); ++i) {
    if (joints[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

std::optional<BvhFile> parse_bvh(std::string_view text, BvhError& error, const BvhLimits& limits) {
  Parser p{Tokens(text), error, limits, {}};
  if (!p.run()) return std::nullopt;
  return std::move(p.file);
}

void bvh_globals(const BvhFile& file, std::size_t k, std::vector<Eigen::Quaterniond>& rotation,
                 std::vector<Eigen::Vector3d>& position, const Eigen::Quaterniond& to_y_up) {
  rotation.resize(file.joints.size());
  position.resize(file.joints.size());
  for (std::size_t b = 0; b < file.joints.size(); ++b) {
    const BvhJoint& bj = file.joints[b];
    Eigen::Quaterniond r = Eigen::Quaterniond::Identity();
    Eigen::Vector3d pos = bj.offset;
    bool has_pos = false;
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
    for (std::size_t c = 0; c < bj.channels.size(); ++c) {
      const double v = file.value(k, bj.first_channel + c);
      const auto ch = static_cast<int>(bj.channels[c]);
      if (ch < 3) {
        p[ch] = v;
        has_pos = true;
      } else {
        r = r * Eigen::Quaterniond(Eigen::AngleAxisd(v * kRad, Eigen::Vector3d::Unit(ch - 3)));
      }
    }
    if (has_pos) pos = p;  // position channels replace the offset
    if (bj.parent < 0) {
      rotation[b] = r;
      position[b] = pos;
    } else {
      const auto pi = static_cast<std::size_t>(bj.parent);
      position[b] = position[pi] + rotation[pi] * pos;
      rotation[b] = (rotation[pi] * r).normalized();
    }
  }
  if (to_y_up.w() == 1.0) return;  // a Y-up file, as nearly all are
  for (std::size_t b = 0; b < file.joints.size(); ++b) {
    rotation[b] = (to_y_up * rotation[b] * to_y_up.conjugate()).normalized();
    position[b] = to_y_up * position[b];
  }
}

std::optional<BvhJointMap> parse_joint_map(std::string_view text, BvhError& error) {
  BvhJointMap map;
  std::map<std::string, int> first_line;
  int line = 0;
  std::size_t pos = 0;
  const auto trim = [](std::string_view s) {
    while (!s.empty() && is_space(s.front())) s.remove_prefix(1);
    while (!s.empty() && is_space(s.back())) s.remove_suffix(1);
    return s;
  };
  while (pos <= text.size()) {
    ++line;
    const std::size_t nl = text.find('\n', pos);
    std::string_view l =
        text.substr(pos, nl == std::string_view::npos ? text.size() - pos : nl - pos);
    pos = nl == std::string_view::npos ? text.size() + 1 : nl + 1;
    if (const auto hash = l.find('#'); hash != std::string_view::npos) l = l.substr(0, hash);
    l = trim(l);
    if (l.empty()) continue;
    const auto eq = l.find('=');
    if (eq == std::string_view::npos) {
      error = {line, "expected 'bvh_joint = skeleton_joint'"};
      return std::nullopt;
    }
    const std::string bvh_name(trim(l.substr(0, eq)));
    const std::string_view ours = trim(l.substr(eq + 1));
    if (bvh_name.empty() || ours.empty()) {
      error = {line, "expected 'bvh_joint = skeleton_joint' (a name on each side)"};
      return std::nullopt;
    }
    std::optional<skel::JointIndex> j;
    for (std::size_t k = 0; k < skel::kJointCount; ++k) {
      if (skel::joint_name(static_cast<skel::JointIndex>(k)) == ours)
        j = static_cast<skel::JointIndex>(k);
    }
    if (!j) {
      error = {line, "unknown skeleton joint '" + std::string(ours) +
                         "' (fusion/skeleton.hpp names, e.g. right_index_proximal)"};
      return std::nullopt;
    }
    if (const auto it = first_line.find(bvh_name); it != first_line.end()) {
      error = {line, "BVH joint '" + bvh_name + "' mapped twice (first on line " +
                         std::to_string(it->second) + ")"};
      return std::nullopt;
    }
    first_line[bvh_name] = line;
    map[bvh_name] = *j;
  }
  return map;
}

BvhJointMap identity_joint_map(const BvhFile& file) {
  BvhJointMap map;
  for (const BvhJoint& b : file.joints) {
    for (std::size_t k = 0; k < skel::kJointCount; ++k) {
      if (skel::joint_name(static_cast<skel::JointIndex>(k)) == b.name)
        map[b.name] = static_cast<skel::JointIndex>(k);
    }
  }
  return map;
}

namespace {

// Joints of ours whose rest position, seen from joint j, orients j's
// segment, nearest first; a pair means their midpoint (the chest's
// segment ends between the shoulders).
std::vector<std::vector<skel::JointIndex>> segment_ends(skel::JointIndex j) {
  using BJ = skel::BodyJoint;
  using skel::joint;
  const auto b = [](BJ x) { return joint(x); };
  if (j == b(BJ::hips)) return {{b(BJ::spine)}, {b(BJ::chest)}};
  if (j == b(BJ::spine)) return {{b(BJ::chest)}};
  if (j == b(BJ::chest))
    return {{b(BJ::left_shoulder), b(BJ::right_shoulder)},
            {b(BJ::left_upper_arm), b(BJ::right_upper_arm)}};
  for (const skel::Side side : {skel::Side::left, skel::Side::right}) {
    const bool l = side == skel::Side::left;
    const skel::JointIndex wrist = joint(side, skel::HandJoint::wrist);
    if (j == b(l ? BJ::left_shoulder : BJ::right_shoulder))
      return {{b(l ? BJ::left_upper_arm : BJ::right_upper_arm)},
              {b(l ? BJ::left_forearm : BJ::right_forearm)}};
    if (j == b(l ? BJ::left_upper_arm : BJ::right_upper_arm))
      return {{b(l ? BJ::left_forearm : BJ::right_forearm)}, {wrist}};
    if (j == b(l ? BJ::left_forearm : BJ::right_forearm)) return {{wrist}};
    if (j == wrist)
      return {{joint(side, skel::HandJoint::middle_proximal)},
              {joint(side, skel::HandJoint::middle_metacarpal)}};
    const int first = static_cast<int>(wrist) - static_cast<int>(skel::HandJoint::wrist);
    const int h = static_cast<int>(j) - first;
    // Finger joints (thumb_metacarpal … little_distal): the next ones of
    // the same finger, up to its tip (every fifth from thumb_tip).
    constexpr int kFirstFinger = static_cast<int>(skel::HandJoint::thumb_metacarpal);
    constexpr int kFirstTip = static_cast<int>(skel::HandJoint::thumb_tip);
    if (h >= kFirstFinger && h < static_cast<int>(skel::kHandJointCount) &&
        (h - kFirstTip) % 5 != 0) {
      std::vector<std::vector<skel::JointIndex>> out;
      for (int n = h + 1; n < static_cast<int>(skel::kHandJointCount); ++n) {
        out.push_back({static_cast<skel::JointIndex>(first + n)});
        if ((n - kFirstTip) % 5 == 0) break;
      }
      return out;
    }
  }
  return {};
}

// C: our rest direction `ours` onto the actor's `actor` (both our frame).
// The roll about them: the lateral directions (left − right, zero where
// there are none) when both are well off their segments, else the body's
// forward (ours +y, the actor's `actor_forward`), else the shortest arc.
Eigen::Quaterniond align_rest(Eigen::Vector3d ours, Eigen::Vector3d actor,
                              const Eigen::Vector3d& ours_lateral,
                              const Eigen::Vector3d& actor_lateral,
                              const Eigen::Vector3d& actor_forward) {
  ours.normalize();
  actor.normalize();
  const auto off = [](const Eigen::Vector3d& a, const Eigen::Vector3d& v) {
    return v.norm() > 0 && a.cross(v).norm() > 0.5 * v.norm();
  };
  const auto frame = [](const Eigen::Vector3d& a, const Eigen::Vector3d& v) {
    Eigen::Matrix3d m;
    m.col(0) = a;
    m.col(1) = (v - v.dot(a) * a).normalized();
    m.col(2) = a.cross(m.col(1));
    return m;
  };
  if (off(ours, ours_lateral) && off(actor, actor_lateral))
    return Eigen::Quaterniond(frame(actor, actor_lateral) * frame(ours, ours_lateral).transpose())
        .normalized();
  const Eigen::Vector3d fwd = Eigen::Vector3d::UnitY();
  if (off(ours, fwd) && off(actor, actor_forward))
    return Eigen::Quaterniond(frame(actor, actor_forward) * frame(ours, fwd).transpose())
        .normalized();
  return Eigen::Quaterniond::FromTwoVectors(ours, actor).normalized();
}

// The rest geometry of a BVH (every channel zero: offsets only, file
// units), turned into the Y-up frame by to_y_up (bvh_up_axis.hpp).
struct RestGeometry {
  std::vector<Eigen::Vector3d> position;
  std::vector<std::vector<std::size_t>> children;
  double tiny = 0;  // lengths below this are no direction
  Eigen::Quaterniond to_y_up;

  RestGeometry(const BvhFile& f, const Eigen::Quaterniond& turn)
      : position(f.joints.size()), children(f.joints.size()), to_y_up(turn) {
    double extent = 0;
    for (std::size_t b = 0; b < f.joints.size(); ++b) {
      const BvhJoint& j = f.joints[b];
      position[b] = j.offset;
      if (j.parent >= 0) {
        const auto p = static_cast<std::size_t>(j.parent);
        position[b] += position[p];
        children[p].push_back(b);
      }
      extent = std::max(extent, position[b].cwiseAbs().maxCoeff());
    }
    for (auto& p : position) p = to_y_up * p;
    tiny = 1e-9 * (1.0 + (std::isfinite(extent) ? extent : 0.0));
  }

  // The first point at or below joint b that is away from its parent
  // (through zero-length joints such as CMU's LHipJoint).
  Eigen::Vector3d point_below(const BvhFile& f, std::size_t b) const {
    while (f.joints[b].offset.norm() <= tiny && !children[b].empty()) b = children[b].front();
    return position[b];
  }

  // The joint's own bone: the mean of its children's offsets (through
  // zero-length children to theirs), else its End Site.
  Eigen::Vector3d bone(const BvhFile& f, std::size_t b) const { return to_y_up * file_bone(f, b); }

  // The same in the file's axes.
  Eigen::Vector3d file_bone(const BvhFile& f, std::size_t b) const {
    const BvhJoint& j = f.joints[b];
    if (children[b].empty()) return j.has_end_site ? j.end_offset : Eigen::Vector3d::Zero();
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (const std::size_t c : children[b]) {
      const Eigen::Vector3d& o = f.joints[c].offset;
      sum += o.norm() > tiny ? o : file_bone(f, c);
    }
    return sum / static_cast<double>(children[b].size());
  }
};

constexpr double kHipsHeightPerStature = 0.95 / 1.75;  // the standing trainee's

// What the rest geometry leaves open, the motion settles: an arm's roll
// about its own axis where an exporter's frames differ between the sides
// (Bandai: the right arm's bones along −X, its frames half a turn about
// the vertical from the left's) or its hinge is oblique, and the lumbar
// segment's roll (it has no side branches). Exporters' axis conventions
// differ by quarter turns, so rest_rolls gives, per mapped joint of ours,
// a multiple of a quarter turn about its rest axis applied after C_j (a
// clip in our own rest gets none):
//   arm (shoulder down to the fingertips, one rigid roll per side): the
//     forearm's swing off the upper arm's axis (summed over the clip,
//     weighted by the sine of the flexion) turned onto our flexion side,
//     +y (anat::set_arm flexes the elbow forward); kept when the elbow
//     never bends more than 20°;
//   spine: the mean twist relative to the hips (about the vertical)
//     removed — a lumbar spine turns both ways about its neutral.
constexpr double kMinElbowSine = 0.34;  // sin 20°
constexpr double kSameRestRad = 1e-3;   // ≈ 0.06°

double quarter_turns(double angle) {
  constexpr double kQuarter = std::numbers::pi / 2;
  return kQuarter * std::round(angle / kQuarter);
}

using SidePair = std::pair<skel::BodyJoint, skel::BodyJoint>;  // left, right

// The first of `pairs` whose both joints are mapped and apart at rest
// (collarbones may all start at one point on the spine).
std::optional<SidePair> spread_pair(const RestGeometry& rest,
                                    const std::array<int, skel::kJointCount>& bvh_of,
                                    std::initializer_list<SidePair> pairs) {
  for (const auto& [l, r] : pairs) {
    const int bl = bvh_of[skel::joint(l)], br = bvh_of[skel::joint(r)];
    if (bl < 0 || br < 0) continue;
    const Eigen::Vector3d spread =
        rest.position[static_cast<std::size_t>(bl)] - rest.position[static_cast<std::size_t>(br)];
    if (spread.norm() > rest.tiny) return SidePair{l, r};
  }
  return std::nullopt;
}

// Left − right of the legs (the sided children of BVH joint `hips`) at
// rest, if it has both.
std::optional<Eigen::Vector3d> leg_spread(const BvhFile& f, const RestGeometry& rest,
                                          std::size_t hips) {
  std::array<std::optional<Eigen::Vector3d>, 2> leg;
  for (const std::size_t c : rest.children[hips]) {
    if (const auto side = bvh_joint_side(f.joints[c].name))
      leg[static_cast<std::size_t>(*side)] = rest.point_below(f, c);
  }
  if (!leg[0] || !leg[1]) return std::nullopt;
  return *leg[0] - *leg[1];
}

Eigen::Vector3d rest_spread(const RestGeometry& rest,
                            const std::array<int, skel::kJointCount>& bvh_of, const SidePair& p) {
  return rest.position[static_cast<std::size_t>(bvh_of[skel::joint(p.first)])] -
         rest.position[static_cast<std::size_t>(bvh_of[skel::joint(p.second)])];
}

// The way the actor faces at rest, in our frame, where the rest pose
// stands (the spine within 30° of up): its left (the spread of the upper
// arms, else of the collarbones, else of the legs; left − right) crossed
// with up, to the nearest quarter turn about up — exporters face an axis,
// most of them ours (+y), some the other way (−Z in BVH). +y where the
// rest does not stand (bones laid along X: the motion settles the rolls).
Eigen::Vector3d actor_forward(const BvhFile& f, const RestGeometry& rest,
                              const std::array<int, skel::kJointCount>& bvh_of) {
  using BJ = skel::BodyJoint;
  const int hips = bvh_of[skel::joint(BJ::hips)];
  const int chest = bvh_of[skel::joint(BJ::chest)] >= 0 ? bvh_of[skel::joint(BJ::chest)]
                                                        : bvh_of[skel::joint(BJ::spine)];
  if (hips < 0 || chest < 0) return Eigen::Vector3d::UnitY();
  const Eigen::Vector3d spine = bvh::from_bvh(rest.position[static_cast<std::size_t>(chest)] -
                                              rest.position[static_cast<std::size_t>(hips)]);
  constexpr double kStandingCos = 0.87;  // cos 30°
  if (!(spine.z() > kStandingCos * spine.norm())) return Eigen::Vector3d::UnitY();
  std::optional<Eigen::Vector3d> left;
  if (const auto arms = spread_pair(
          rest, bvh_of,
          {{BJ::left_upper_arm, BJ::right_upper_arm}, {BJ::left_shoulder, BJ::right_shoulder}})) {
    left = rest_spread(rest, bvh_of, *arms);
  } else {
    left = leg_spread(f, rest, static_cast<std::size_t>(hips));
  }
  if (!left || !(left->norm() > rest.tiny)) return Eigen::Vector3d::UnitY();
  const Eigen::Vector3d facing = bvh::from_bvh(*left).cross(Eigen::Vector3d::UnitZ());
  if (!(std::hypot(facing.x(), facing.y()) > 0)) return Eigen::Vector3d::UnitY();
  const double yaw = quarter_turns(std::atan2(-facing.x(), facing.y()));
  return {-std::sin(yaw), std::cos(yaw), 0.0};
}

std::array<Eigen::Quaterniond, skel::kJointCount> rest_rolls(
    const skel::Skeleton& s, const std::array<int, skel::kJointCount>& bvh_of,
    const std::vector<skel::JointIndex>& moving,
    const std::vector<std::vector<Eigen::Quaterniond>>& locals) {
  std::array<Eigen::Quaterniond, skel::kJointCount> roll;
  roll.fill(Eigen::Quaterniond::Identity());
  const auto samples = [&](skel::JointIndex j) -> const std::vector<Eigen::Quaterniond>* {
    const auto it = std::find(moving.begin(), moving.end(), j);
    return it == moving.end() ? nullptr : &locals[static_cast<std::size_t>(it - moving.begin())];
  };
  using BJ = skel::BodyJoint;
  for (const skel::Side side : {skel::Side::left, skel::Side::right}) {
    const bool l = side == skel::Side::left;
    const skel::JointIndex upper = skel::joint(l ? BJ::left_upper_arm : BJ::right_upper_arm);
    const skel::JointIndex fore = skel::joint(l ? BJ::left_forearm : BJ::right_forearm);
    const auto* f = samples(fore);
    if (bvh_of[upper] < 0 || !f) continue;
    const Eigen::Vector3d u = s.info(upper).bone_axis;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    double largest = 0;
    for (const Eigen::Quaterniond& q : *f) {
      const Eigen::Vector3d d = q * s.info(fore).bone_axis;
      const Eigen::Vector3d off = d - d.dot(u) * u;
      sum += off;
      largest = std::max(largest, off.norm());
    }
    if (!(largest > kMinElbowSine) || !sum.allFinite()) continue;
    const Eigen::Vector3d fwd = (Eigen::Vector3d::UnitY() - u.y() * u).normalized();
    const Eigen::Quaterniond r(
        Eigen::AngleAxisd(quarter_turns(std::atan2(u.dot(fwd.cross(sum)), fwd.dot(sum))), u));
    for (std::size_t j = 0; j < skel::kJointCount; ++j) {
      const auto ji = static_cast<skel::JointIndex>(j);
      if (s.info(ji).side == side && bvh_of[j] >= 0) roll[j] = r;
    }
  }
  const skel::JointIndex spine = skel::joint(BJ::spine);
  if (const auto* sp = samples(spine)) {
    const Eigen::Vector3d u = s.info(spine).bone_axis;
    double sn = 0, cs = 0;
    for (const Eigen::Quaterniond& q : *sp) {
      // q = swing · twist, twist about u on the right.
      const double twist = 2 * std::atan2(q.vec().dot(u), q.w());
      sn += std::sin(twist);
      cs += std::cos(twist);
    }
    if (std::hypot(sn, cs) > 1e-9)
      roll[spine] = Eigen::Quaterniond(Eigen::AngleAxisd(quarter_turns(-std::atan2(sn, cs)), u));
  }
  return roll;
}

// W_j ← W_j · roll_j for the mapped joints; unmapped ones follow their
// parent, so local_j ← roll_parent⁻¹ · local_j · roll_j (roll_parent: the
// nearest mapped ancestor's).
void apply_rolls(const skel::Skeleton& s, const std::array<int, skel::kJointCount>& bvh_of,
                 const std::array<Eigen::Quaterniond, skel::kJointCount>& roll,
                 std::array<Eigen::Quaterniond, skel::kJointCount>& align,
                 const std::vector<skel::JointIndex>& moving,
                 std::vector<std::vector<Eigen::Quaterniond>>& locals) {
  std::array<Eigen::Quaterniond, skel::kJointCount> eff;
  for (const skel::JointIndex j : s.kinematic_order()) {
    const skel::JointIndex p = s.info(j).parent;
    if (bvh_of[j] >= 0) {
      eff[j] = roll[j];
      align[j] = (align[j] * roll[j]).normalized();
    } else {
      eff[j] = p == skel::kNoParent ? Eigen::Quaterniond::Identity() : eff[p];
    }
  }
  for (std::size_t i = 0; i < moving.size(); ++i) {
    const skel::JointIndex j = moving[i];
    const Eigen::Quaterniond before = eff[s.info(j).parent].conjugate();
    for (auto& q : locals[i]) q = (before * q * eff[j]).normalized();
  }
}

// The arms onto our arm's joints (arm_retarget.hpp): the actor's elbow
// hinge turned onto ours, the wrist flexion and deviation, the forearm's
// pronation taken from the hand joint where the actor's skeleton put it.
// The hand's world rotation is unchanged.
void arms_onto_our_joints(const skel::Skeleton& s, const std::vector<skel::JointIndex>& moving,
                          std::vector<std::vector<Eigen::Quaterniond>>& locals) {
  const auto index = [&](skel::JointIndex j) -> std::optional<std::size_t> {
    const auto it = std::find(moving.begin(), moving.end(), j);
    if (it == moving.end()) return std::nullopt;
    return static_cast<std::size_t>(it - moving.begin());
  };
  using BJ = skel::BodyJoint;
  for (const skel::Side side : {skel::Side::left, skel::Side::right}) {
    const bool left = side == skel::Side::left;
    const auto u = index(skel::joint(left ? BJ::left_upper_arm : BJ::right_upper_arm));
    const auto f = index(skel::joint(left ? BJ::left_forearm : BJ::right_forearm));
    const auto w = index(skel::joint(side, skel::HandJoint::wrist));
    if (!f) continue;
    const double turn = u ? elbow_hinge_turn(s, side, locals[*f]) : 0.0;
    for (std::size_t k = 0; k < locals[*f].size(); ++k) {
      fit_arm_to_joints(s, side, turn, u ? &locals[*u][k] : nullptr, locals[*f][k],
                        w ? &locals[*w][k] : nullptr);
    }
  }
}

}  // namespace

std::unique_ptr<BvhMotion> BvhMotion::create(const BvhFile& file, const BvhJointMap& map,
                                             const skel::Skeleton& s,
                                             const BvhImportOptions& options, std::string& error) {
  if (file.frames == 0) {
    error = "the BVH has no frames";
    return nullptr;
  }
  if (options.metres_per_unit &&
      (!(*options.metres_per_unit > 0) || !std::isfinite(*options.metres_per_unit))) {
    error = "metres_per_unit must be positive";
    return nullptr;
  }
  std::array<int, skel::kJointCount> bvh_of{};
  bvh_of.fill(-1);
  std::set<skel::JointIndex> targets;
  for (const auto& [name, j] : map) {
    const int b = file.find(name);
    if (b < 0) {
      error = "joint map names BVH joint '" + name + "', which the file does not have";
      return nullptr;
    }
    if (!targets.insert(j).second) {
      error = "joint map: two BVH joints drive '" + std::string(skel::joint_name(j)) + "'";
      return nullptr;
    }
    bvh_of[j] = b;
  }
  const skel::JointIndex hips = skel::joint(skel::BodyJoint::hips);
  if (bvh_of[hips] < 0) {
    error = "joint map: no BVH joint drives 'hips'";
    return nullptr;
  }

  std::unique_ptr<BvhMotion> m(new BvhMotion());
  m->name_ = options.name;
  m->frame_time_ = file.frame_time;
  m->frames_ = file.frames;
  m->skeleton_ = s;

  // Which way is up: given, or the spine's mean direction over the clip.
  BvhUp up;
  if (options.up_axis) {
    const auto named = named_bvh_up(*options.up_axis);
    if (!named) {
      error = "up axis '" + *options.up_axis + "' is not y or z";
      return nullptr;
    }
    up = *named;
  } else {
    const skel::JointIndex chest = skel::joint(skel::BodyJoint::chest);
    const skel::JointIndex spine = skel::joint(skel::BodyJoint::spine);
    const int above = bvh_of[chest] >= 0 ? bvh_of[chest] : bvh_of[spine];
    if (above >= 0) {
      up = detect_bvh_up(file, static_cast<std::size_t>(bvh_of[hips]),
                         static_cast<std::size_t>(above));
    }
  }
  m->up_axis_ = up.axis;

  // Rest-pose alignment (see the header).
  const RestGeometry rest(file, up.to_y_up);
  std::array<Eigen::Vector3d, skel::kJointCount> ours_rest;
  for (const skel::JointIndex j : s.kinematic_order()) {
    const skel::JointIndex p = s.info(j).parent;
    ours_rest[j] =
        (p == skel::kNoParent ? Eigen::Vector3d::Zero() : ours_rest[p]) + s.info(j).rest_offset;
  }
  m->align_.fill(Eigen::Quaterniond::Identity());
  const Eigen::Vector3d forward = actor_forward(file, rest, bvh_of);
  for (const skel::JointIndex j : s.kinematic_order()) {
    const int b = bvh_of[j];
    if (b < 0) continue;
    const auto bi = static_cast<std::size_t>(b);
    Eigen::Vector3d ours = s.info(j).bone_axis;
    Eigen::Vector3d actor = bvh::from_bvh(rest.bone(file, bi));
    for (const auto& ends : segment_ends(j)) {
      Eigen::Vector3d o = Eigen::Vector3d::Zero(), a = Eigen::Vector3d::Zero();
      bool all = true;
      for (const skel::JointIndex e : ends) {
        all = all && bvh_of[e] >= 0;
        if (!all) break;
        o += ours_rest[e];
        a += rest.position[static_cast<std::size_t>(bvh_of[e])];
      }
      if (!all) continue;
      const double n = static_cast<double>(ends.size());
      o = o / n - ours_rest[j];
      a = bvh::from_bvh(a / n - rest.position[bi]);
      if (a.norm() > rest.tiny && o.norm() > 1e-9) {
        ours = o;
        actor = a;
        break;
      }
    }
    Eigen::Vector3d ours_lateral = Eigen::Vector3d::Zero(), actor_lateral = ours_lateral;
    if (j == hips) {
      // The legs (sided children of the hips) give the pelvis's width.
      if (const auto legs = leg_spread(file, rest, bi)) {
        ours_lateral = -Eigen::Vector3d::UnitX();
        actor_lateral = bvh::from_bvh(*legs);
      }
    } else if (j == skel::joint(skel::BodyJoint::chest)) {
      // The arms' tops give the shoulders' width: the collarbones' inner
      // ends, or the shoulder joints where the collarbones all start at
      // one point on the spine (3ds Max-style skeletons).
      using BJ = skel::BodyJoint;
      if (const auto tops = spread_pair(rest, bvh_of,
                                        {{BJ::left_shoulder, BJ::right_shoulder},
                                         {BJ::left_upper_arm, BJ::right_upper_arm}})) {
        ours_lateral = ours_rest[skel::joint(tops->first)] - ours_rest[skel::joint(tops->second)];
        actor_lateral = bvh::from_bvh(rest_spread(rest, bvh_of, *tops));
      }
    }
    if (actor.allFinite() && actor.norm() > rest.tiny && actor_lateral.allFinite()) {
      const Eigen::Quaterniond c = align_rest(ours, actor, ours_lateral, actor_lateral, forward);
      // Rests that agree to the printed digits (our own exports: offsets
      // in µm, a short thumb bone's direction good to ~1e-5 rad) are ours.
      if (c.angularDistance(Eigen::Quaterniond::Identity()) > kSameRestRad) m->align_[j] = c;
    } else {
      // No bone to go by (a hand ending in a zero End Site): the rest
      // frame is the segment above's, as in ours (zero local at rest).
      for (skel::JointIndex p = s.info(j).parent; p != skel::kNoParent; p = s.info(p).parent) {
        if (bvh_of[p] >= 0) {
          m->align_[j] = m->align_[p];
          break;
        }
      }
    }
  }
  for (const skel::Side side : {skel::Side::left, skel::Side::right}) {
    for (std::size_t h = 0; h < skel::kHandJointCount; ++h) {
      const auto hj = static_cast<skel::HandJoint>(h);
      if (hj != skel::HandJoint::wrist && bvh_of[skel::joint(side, hj)] >= 0)
        m->fingers_[static_cast<std::size_t>(side)] = true;
    }
  }
  for (std::size_t j = 0; j < skel::kJointCount; ++j) {
    if (bvh_of[j] >= 0 && j != hips) m->moving_.push_back(static_cast<skel::JointIndex>(j));
  }

  // Every frame: the BVH globals, then our world and local rotations.
  std::vector<Eigen::Vector3d> hips_bvh;  // hips position, BVH frame, file units
  std::vector<Eigen::Quaterniond> hips_rot;
  std::vector<std::vector<Eigen::Quaterniond>> locals(m->moving_.size());
  hips_bvh.reserve(file.frames);
  hips_rot.reserve(file.frames);
  for (auto& l : locals) l.reserve(file.frames);
  std::vector<Eigen::Quaterniond> g_rot(file.joints.size());
  std::vector<Eigen::Vector3d> g_pos(file.joints.size());
  std::array<Eigen::Quaterniond, skel::kJointCount> world;
  std::array<Eigen::Quaterniond, skel::kJointCount> local;
  for (std::size_t k = 0; k < file.frames; ++k) {
    bvh_globals(file, k, g_rot, g_pos, up.to_y_up);
    for (const skel::JointIndex j : s.kinematic_order()) {
      const skel::JointIndex parent = s.info(j).parent;
      const Eigen::Quaterniond parent_world =
          parent == skel::kNoParent ? Eigen::Quaterniond::Identity() : world[parent];
      if (bvh_of[j] >= 0) {
        world[j] =
            (bvh::from_bvh(g_rot[static_cast<std::size_t>(bvh_of[j])]) * m->align_[j]).normalized();
        local[j] = (parent_world.conjugate() * world[j]).normalized();
      } else {
        world[j] = parent_world;
      }
    }
    const Eigen::Vector3d& hp = g_pos[static_cast<std::size_t>(bvh_of[hips])];
    if (!hp.allFinite() || hp.cwiseAbs().maxCoeff() > 1e12) {
      error = "frame " + std::to_string(k) + ": the hips position overflows";
      return nullptr;
    }
    hips_bvh.push_back(hp);
    hips_rot.push_back(world[hips]);
    for (std::size_t i = 0; i < m->moving_.size(); ++i) locals[i].push_back(local[m->moving_[i]]);
  }
  apply_rolls(s, bvh_of, rest_rolls(s, bvh_of, m->moving_, locals), m->align_, m->moving_, locals);
  arms_onto_our_joints(s, m->moving_, locals);

  // Scale: given, or the median hips height onto ours (else the rest
  // skeleton's extent onto the body's height).
  if (options.metres_per_unit) {
    m->metres_per_unit_ = *options.metres_per_unit;
  } else {
    std::vector<double> heights;
    heights.reserve(hips_bvh.size());
    for (const auto& p : hips_bvh) heights.push_back(p.y());
    std::nth_element(heights.begin(),
                     heights.begin() + static_cast<std::ptrdiff_t>(heights.size() / 2),
                     heights.end());
    const double median = heights[heights.size() / 2];
    Eigen::Vector3d lo = rest.position.front(), hi = lo;
    for (const auto& p : rest.position) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    const double extent = (hi - lo).maxCoeff();
    const double height = s.measurements().height;
    m->metres_per_unit_ = median > rest.tiny   ? kHipsHeightPerStature * height / median
                          : extent > rest.tiny ? height / extent
                                               : 1.0;
    if (!std::isfinite(m->metres_per_unit_) || !(m->metres_per_unit_ > 0)) m->metres_per_unit_ = 1;
  }

  // The spline's samples.
  const std::size_t dims = 6 + 3 * m->moving_.size();
  std::vector<double> samples(dims * file.frames);
  const Eigen::Vector3d start = bvh::from_bvh(hips_bvh.front()) * m->metres_per_unit_;
  const Eigen::Vector3d shift =
      options.start_at_origin ? Eigen::Vector3d(start.x(), start.y(), 0) : Eigen::Vector3d::Zero();
  m->hips_ref_ = hips_rot.front();
  const std::vector<Eigen::Vector3d> hips_v = rotation_coordinates(hips_rot, m->hips_ref_);
  m->ref_.fill(Eigen::Quaterniond::Identity());
  for (std::size_t k = 0; k < file.frames; ++k) {
    double* row = &samples[k * dims];
    const Eigen::Vector3d p = bvh::from_bvh(hips_bvh[k]) * m->metres_per_unit_ - shift;
    if (!p.allFinite()) {
      error = "frame " + std::to_string(k) + ": the hips position overflows";
      return nullptr;
    }
    for (int i = 0; i < 3; ++i) {
      row[i] = p[i];
      row[3 + i] = hips_v[k][i];
    }
  }
  for (std::size_t i = 0; i < m->moving_.size(); ++i) {
    const skel::JointIndex j = m->moving_[i];
    m->ref_[j] = locals[i].front();
    const std::vector<Eigen::Vector3d> v = rotation_coordinates(locals[i], m->ref_[j]);
    for (std::size_t k = 0; k < file.frames; ++k) {
      for (std::size_t c = 0; c < 3; ++c)
        samples[k * dims + 6 + 3 * i + c] = v[k][static_cast<int>(c)];
    }
  }
  m->spline_ = CubicSpline(dims, std::move(samples), file.frame_time);
  return m;
}

double BvhMotion::duration() const { return static_cast<double>(frames_ - 1) * frame_time_; }

void BvhMotion::evaluate(double t, Eigen::Vector3d& hips_position,
                         Eigen::Quaterniond& hips_rotation,
                         std::array<Eigen::Quaterniond, skel::kJointCount>& local) const {
  std::array<double, 6 + 3 * skel::kJointCount> v{};
  spline_.eval(t, std::span<double>(v.data(), spline_.dims()));
  hips_position = Eigen::Vector3d(v[0], v[1], v[2]);
  hips_rotation = (hips_ref_ * dem::exp_rot(Eigen::Vector3d(v[3], v[4], v[5]))).normalized();
  local = ref_;
  for (std::size_t i = 0; i < moving_.size(); ++i) {
    const Eigen::Vector3d e(v[6 + 3 * i], v[7 + 3 * i], v[8 + 3 * i]);
    local[moving_[i]] = (ref_[moving_[i]] * dem::exp_rot(e)).normalized();
  }
  local[skel::joint(skel::BodyJoint::hips)] = Eigen::Quaterniond::Identity();
}

Eigen::Quaterniond BvhMotion::local(std::size_t k, skel::JointIndex j) const {
  Eigen::Vector3d hp;
  Eigen::Quaterniond hr;
  std::array<Eigen::Quaterniond, skel::kJointCount> l;
  evaluate(static_cast<double>(std::min(k, frames_ - 1)) * frame_time_, hp, hr, l);
  return l[j];
}

BodyPose BvhMotion::pose(const skel::Skeleton& s, double t) const {
  BodyPose p;
  Eigen::Vector3d hp;
  Eigen::Quaterniond hr;
  evaluate(t, hp, hr, p.local);
  // forward_kinematics puts the hips at root · σ(rest offset, local[hips]);
  // local[hips] is identity, so the root undoes the rest offset.
  const skel::JointIndex hips = skel::joint(skel::BodyJoint::hips);
  const dem::DualQuat world = dem::from_rotation_translation(hr, hp);
  p.root = world * dem::inverse(dem::from_rotation_translation(Eigen::Quaterniond::Identity(),
                                                               s.info(hips).rest_offset));
  return p;
}

BodyAngles BvhMotion::angles(double t) const {
  const BodyPose p = pose(skeleton_, t);
  BodyAngles a;
  const skel::JointIndex hips = skel::joint(skel::BodyJoint::hips);
  const dem::DualQuat world =
      p.root * dem::from_rotation_translation(p.local[hips], skeleton_.info(hips).rest_offset);
  a.root_position = dem::translation(world);
  // Heading: the yaw of the body's forward (+y) about up, 0 = north (+y).
  const Eigen::Vector3d fwd = world.real * Eigen::Vector3d::UnitY();
  a.heading = std::atan2(-fwd.x(), fwd.y());
  for (const skel::Side side : {skel::Side::left, skel::Side::right}) {
    anat::HandAngles& h = a.hands[static_cast<std::size_t>(side)];
    const auto flex = [&](skel::HandJoint j) {
      const skel::JointIndex i = skel::joint(side, j);
      return anat::flexion_of(skeleton_, i, p.local[i]);
    };
    using HJ = skel::HandJoint;
    h.thumb.mcp_flexion = flex(HJ::thumb_proximal);
    h.thumb.ip_flexion = flex(HJ::thumb_distal);
    const std::array<std::array<HJ, 3>, 4> fingers = {{
        {HJ::index_proximal, HJ::index_intermediate, HJ::index_distal},
        {HJ::middle_proximal, HJ::middle_intermediate, HJ::middle_distal},
        {HJ::ring_proximal, HJ::ring_intermediate, HJ::ring_distal},
        {HJ::little_proximal, HJ::little_intermediate, HJ::little_distal},
    }};
    for (std::size_t f = 0; f < 4; ++f) {
      h.fingers[f].mcp_flexion = flex(fingers[f][0]);
      h.fingers[f].pip_flexion = flex(fingers[f][1]);
      h.fingers[f].dip_flexion = flex(fingers[f][2]);
    }
  }
  return a;
}

}  // namespace demtrack::sim
