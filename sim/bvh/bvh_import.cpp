#include "sim/bvh/bvh_import.hpp"

#include <charconv>
#include <cmath>
#include <numbers>
#include <set>
#include <system_error>

#include "fusion/anatomy.hpp"
#include "fusion/dem.hpp"
#include "sim/bvh/bvh_skeleton.hpp"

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

std::unique_ptr<BvhMotion> BvhMotion::create(const BvhFile& file, const BvhJointMap& map,
                                             const skel::Skeleton& s,
                                             const BvhImportOptions& options, std::string& error) {
  if (file.frames == 0) {
    error = "the BVH has no frames";
    return nullptr;
  }
  if (!(options.metres_per_unit > 0) || !std::isfinite(options.metres_per_unit)) {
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
  m->skeleton_ = s;
  m->hips_.reserve(file.frames);
  m->local_.reserve(file.frames);
  std::vector<Eigen::Quaterniond> g_rot(file.joints.size());
  std::vector<Eigen::Vector3d> g_pos(file.joints.size());
  std::array<Eigen::Quaterniond, skel::kJointCount> world;
  for (std::size_t k = 0; k < file.frames; ++k) {
    // Global transforms of every BVH joint (BVH frame, file units).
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
        g_rot[b] = r;
        g_pos[b] = pos;
      } else {
        const auto pi = static_cast<std::size_t>(bj.parent);
        g_pos[b] = g_pos[pi] + g_rot[pi] * pos;
        g_rot[b] = g_rot[pi] * r;
      }
    }
    // Our joints' world rotations, then local ones.
    std::array<Eigen::Quaterniond, skel::kJointCount> local;
    for (const skel::JointIndex j : s.kinematic_order()) {
      const skel::JointIndex parent = s.info(j).parent;
      const Eigen::Quaterniond parent_world =
          parent == skel::kNoParent ? Eigen::Quaterniond::Identity() : world[parent];
      if (bvh_of[j] >= 0) {
        world[j] = bvh::from_bvh(g_rot[static_cast<std::size_t>(bvh_of[j])]).normalized();
        local[j] = (parent_world.conjugate() * world[j]).normalized();
      } else {
        world[j] = parent_world;
        local[j] = Eigen::Quaterniond::Identity();
      }
    }
    local[hips] = Eigen::Quaterniond::Identity();
    const Eigen::Vector3d& hp = g_pos[static_cast<std::size_t>(bvh_of[hips])];
    if (!hp.allFinite() || !(hp * options.metres_per_unit).allFinite()) {
      error = "frame " + std::to_string(k) + ": the hips position overflows";
      return nullptr;
    }
    m->hips_.push_back({world[hips], bvh::from_bvh(g_pos[static_cast<std::size_t>(bvh_of[hips])]) *
                                         options.metres_per_unit});
    m->local_.push_back(local);
  }
  return m;
}

double BvhMotion::duration() const { return static_cast<double>(hips_.size() - 1) * frame_time_; }

void BvhMotion::at(double t, std::size_t& k, double& w) const {
  const double x = std::isfinite(t) ? t / frame_time_ : 0.0;
  if (!(x > 0)) {
    k = 0;
    w = 0;
    return;
  }
  const double last = static_cast<double>(hips_.size() - 1);
  if (x >= last) {
    k = hips_.size() - 1;
    w = 0;
    return;
  }
  k = static_cast<std::size_t>(std::floor(x));
  w = x - static_cast<double>(k);
}

BodyPose BvhMotion::pose(const skel::Skeleton& s, double t) const {
  std::size_t k = 0;
  double w = 0;
  at(t, k, w);
  const std::size_t k1 = std::min(k + 1, hips_.size() - 1);
  BodyPose p;
  for (std::size_t j = 0; j < skel::kJointCount; ++j)
    p.local[j] = local_[k][j].slerp(w, local_[k1][j]);
  const Eigen::Quaterniond hr = hips_[k].rotation.slerp(w, hips_[k1].rotation);
  const Eigen::Vector3d hp = hips_[k].position + w * (hips_[k1].position - hips_[k].position);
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
