#include "daemon/view/view_messages.hpp"

#include <charconv>
#include <cmath>
#include <span>

namespace demtrack::daemon {

namespace {

// Appends `v` with `decimals` digits after the point ("0" for a non-finite
// value, so the message stays valid JSON).
void put(std::string& out, double v, int decimals) {
  if (!std::isfinite(v)) v = 0;
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::fixed, decimals);
  std::string_view s(buf, static_cast<std::size_t>(r.ptr - buf));
  // "-0.0000" reads as 0 anyway; write it so, for stable bytes.
  if (s.starts_with('-') && s.find_first_not_of("-0.") == std::string_view::npos)
    s.remove_prefix(1);
  out.append(s);
}

void put_int(std::string& out, std::uint64_t v) {
  char buf[24];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
}

void put3(std::string& out, const Eigen::Vector3d& v, int decimals) {
  put(out, v.x(), decimals);
  out += ',';
  put(out, v.y(), decimals);
  out += ',';
  put(out, v.z(), decimals);
}

}  // namespace

ViewJointState view_joint_state(const fusion::JointFlags& f) {
  using fusion::PoseSource;
  switch (f.source) {
    case PoseSource::held: return ViewJointState::held;
    case PoseSource::decaying: return ViewJointState::decaying;
    case PoseSource::invalid: return ViewJointState::invalid;
    case PoseSource::fixed: return ViewJointState::fixed;
    case PoseSource::exact:
    case PoseSource::interpolated:
    case PoseSource::predicted: break;
  }
  if (!f.orientation_valid) return ViewJointState::invalid;
  return f.limit_active ? ViewJointState::limit : ViewJointState::tracked;
}

std::string encode_scene(const skel::Skeleton& skeleton) {
  std::string out = R"({"type":"scene","height":)";
  const double height = skeleton.measurements().height;
  put(out, height, 4);
  out += R"(,"hips_height":)";
  put(out, skel::standing_hips_height(skeleton.measurements()), 4);
  out += R"(,"joints":[)";
  const auto joints = skeleton.joints();
  for (std::size_t i = 0; i < joints.size(); ++i) {
    if (i > 0) out += ',';
    out += R"({"name":")";
    out += skel::joint_name(static_cast<skel::JointIndex>(i));  // snake_case, nothing to escape
    out += R"(","parent":)";
    if (joints[i].parent == skel::kNoParent)
      out += "-1";
    else
      put_int(out, joints[i].parent);
    out += R"(,"rest":[)";
    put3(out, joints[i].rest_offset, 5);
    out += "]}";
  }
  out += "]}";
  return out;
}

std::string encode_frame(const fusion::Frame& frame) {
  std::string out;
  out.reserve(64 + frame.joints.size() * 112);
  out += R"({"type":"frame","t":)";
  put(out, static_cast<double>(frame.t_ns) * 1e-9, 4);
  out += R"(,"seq":)";
  put_int(out, frame.seq);
  out += R"(,"j":[)";
  for (std::size_t i = 0; i < frame.joints.size(); ++i) {
    const fusion::JointState& j = frame.joints[i];
    if (i > 0) out += ',';
    out += '[';
    put3(out, dem::translation(j.world), 4);
    const Eigen::Quaterniond& q = j.world.real;
    out += ',';
    put(out, q.x(), 5);
    out += ',';
    put(out, q.y(), 5);
    out += ',';
    put(out, q.z(), 5);
    out += ',';
    put(out, q.w(), 5);
    out += ',';
    put_int(out, static_cast<std::uint64_t>(view_joint_state(j.flags)));
    out += ',';
    put3(out, j.pose.rot, 4);
    out += ',';
    put3(out, j.rates.rot, 3);
    out += ']';
  }
  out += "]}";
  return out;
}

std::string encode_status(std::string_view status_json) {
  std::string out = R"({"type":"status","status":)";
  out += status_json;
  out += '}';
  return out;
}

}  // namespace demtrack::daemon
