#include "sim/motion/motion.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace demtrack::sim {
namespace {

double mix(double a, double b, double s) { return a + (b - a) * s; }

}  // namespace

BodyAngles lerp(const BodyAngles& a, const BodyAngles& b, double s) {
  BodyAngles r;
  r.root_position = a.root_position + (b.root_position - a.root_position) * s;
  r.heading = mix(a.heading, b.heading, s);
  r.spine = {mix(a.spine.flexion, b.spine.flexion, s), mix(a.spine.lateral, b.spine.lateral, s),
             mix(a.spine.twist, b.spine.twist, s)};
  for (std::size_t i = 0; i < 2; ++i) {
    r.arms[i] = anat::lerp(a.arms[i], b.arms[i], s);
    r.hands[i] = anat::lerp(a.hands[i], b.hands[i], s);
  }
  return r;
}

BodyAngles neutral_pose() {
  BodyAngles a;
  const anat::PostureAngles n = anat::n_pose();  // hanging, a little away from the body
  a.spine = n.spine;
  a.arms = n.arms;
  for (auto& hand : a.hands) {
    hand.thumb = {0.15, 0.2, 0.1, 0.1};
    for (auto& f : hand.fingers) f = {0.20, 0.30, 0.20, 0.0};  // DIP = ⅔ PIP
  }
  return a;
}

BodyPose to_pose(const skel::Skeleton& s, const BodyAngles& a) {
  BodyPose p;
  p.local.fill(Eigen::Quaterniond::Identity());
  // Heading 0 faces north: the body's +y is ENU +y.
  const Eigen::Quaterniond yaw(Eigen::AngleAxisd(a.heading, Eigen::Vector3d::UnitZ()));
  p.root = dem::from_rotation_translation(yaw, a.root_position);
  anat::set_spine(a.spine, p.local);
  for (const skel::Side side : {skel::Side::left, skel::Side::right}) {
    const auto i = static_cast<std::size_t>(side);
    anat::set_arm(s, side, a.arms[i], p.local);
    anat::set_hand(s, side, a.hands[i], p.local);
  }
  return p;
}

double minimum_jerk(double tau) {
  const double t = std::clamp(tau, 0.0, 1.0);
  return t * t * t * (10.0 + t * (-15.0 + 6.0 * t));
}

KeyframeMotion::KeyframeMotion(std::string name, std::vector<Key> keys, Sway sway)
    : name_(std::move(name)), keys_(std::move(keys)), sway_(sway) {
  assert(!keys_.empty() && keys_.front().t == 0.0);
  assert(std::is_sorted(keys_.begin(), keys_.end(),
                        [](const Key& a, const Key& b) { return a.t < b.t; }));
}

BodyAngles KeyframeMotion::angles(double t) const {
  BodyAngles a;
  if (t <= keys_.front().t) {
    a = keys_.front().angles;
  } else if (t >= keys_.back().t) {
    a = keys_.back().angles;
  } else {
    const auto next = std::upper_bound(keys_.begin(), keys_.end(), t,
                                       [](double v, const Key& k) { return v < k.t; });
    const auto prev = next - 1;
    a = lerp(prev->angles, next->angles, minimum_jerk((t - prev->t) / (next->t - prev->t)));
  }
  if (sway_.amplitude > 0) {
    // Two incommensurate sinusoids so the sway never looks periodic.
    const double w = 2.0 * 3.14159265358979323846 * sway_.frequency;
    const double s1 = sway_.amplitude * std::sin(w * t + sway_.phase);
    const double s2 = 0.6 * sway_.amplitude * std::sin(1.618 * w * t + 2.0 * sway_.phase);
    for (auto& arm : a.arms) {
      arm.elevation += s1;
      arm.azimuth += s2;
      arm.elbow_flexion += 0.5 * s1;
      arm.wrist_flexion += s2;
    }
    a.spine.flexion += 0.3 * s2;
  }
  return a;
}

BodyPose KeyframeMotion::pose(const skel::Skeleton& s, double t) const {
  return to_pose(s, angles(t));
}

BodyPose blend(const BodyPose& a, const BodyPose& b, double w) {
  BodyPose r;
  r.root = dem::sclerp(a.root, b.root, w);
  for (std::size_t j = 0; j < skel::kJointCount; ++j) r.local[j] = a.local[j].slerp(w, b.local[j]);
  return r;
}

void Session::add(std::unique_ptr<Motion> m, double blend_s) {
  double start = 0;
  if (!pieces_.empty()) {
    const Piece& last = pieces_.back();
    blend_s = std::clamp(blend_s, 0.0, std::min(last.motion->duration(), m->duration()));
    start = last.start + last.motion->duration() - blend_s;
  } else {
    blend_s = 0;
  }
  pieces_.push_back({std::move(m), start, blend_s});
}

double Session::duration() const {
  return pieces_.empty() ? 0.0 : pieces_.back().start + pieces_.back().motion->duration();
}

std::pair<const Session::Piece*, const Session::Piece*> Session::at(double t) const {
  assert(!pieces_.empty());
  // The last piece that has started; blend with its predecessor while the
  // two overlap.
  std::size_t i = 0;
  while (i + 1 < pieces_.size() && pieces_[i + 1].start <= t) ++i;
  const Piece& cur = pieces_[i];
  if (i == 0 || cur.blend <= 0 || t >= cur.start + cur.blend) return {&cur, nullptr};
  return {&cur, &pieces_[i - 1]};
}

BodyPose Session::pose(const skel::Skeleton& s, double t) const {
  const auto [cur, prev] = at(t);
  BodyPose now = cur->motion->pose(s, t - cur->start);  // moved out when alone
  if (!prev) return now;
  const BodyPose before = prev->motion->pose(s, t - prev->start);
  return blend(before, now, minimum_jerk((t - cur->start) / cur->blend));
}

BodyAngles Session::angles(double t) const {
  const auto [cur, prev] = at(t);
  BodyAngles now = cur->motion->angles(t - cur->start);
  if (!prev) return now;
  return lerp(prev->motion->angles(t - prev->start), now,
              minimum_jerk((t - cur->start) / cur->blend));
}

std::vector<std::pair<double, std::string_view>> Session::timeline() const {
  std::vector<std::pair<double, std::string_view>> out;
  for (const Piece& p : pieces_) out.emplace_back(p.start, p.motion->name());
  return out;
}

std::size_t Session::drop_before(double t) {
  // Piece 0 is needed until its successor has started and blended in.
  std::size_t n = 0;
  while (n + 1 < pieces_.size() && pieces_[n + 1].start + pieces_[n + 1].blend <= t) ++n;
  pieces_.erase(pieces_.begin(), pieces_.begin() + static_cast<std::ptrdiff_t>(n));
  return n;
}

}  // namespace demtrack::sim
