#include "sim/motion/clip_motion.hpp"

#include <algorithm>
#include <cmath>

namespace demtrack::sim {

ClipPlayback::ClipPlayback(std::shared_ptr<const Motion> clip, double ease_s,
                           const Eigen::Vector3d& offset, double hold_s)
    : clip_(std::move(clip)),
      ease_s_(std::clamp(ease_s, 0.0, std::max(0.0, clip_->duration()))),
      offset_(offset),
      hold_s_(std::max(0.0, hold_s)) {}

double ClipPlayback::playback_end() const { return clip_->duration() + ease_s_; }

double ClipPlayback::duration() const { return playback_end() + hold_s_; }

namespace {
// Clip time covered u s into an ease of length e (speed minimum_jerk(u/e)):
// its integral e s⁴ (5/2 − 3 s + s²) reaches e/2 at s = 1, where the speed
// is 1 with zero derivative.
double eased(double u, double e) {
  const double s = u / e;
  return e * s * s * s * s * (2.5 + s * (-3.0 + s));
}
}  // namespace

double ClipPlayback::clip_time(double t) const {
  const double end = playback_end();
  if (!(t > 0)) return 0;
  if (t >= end) return clip_->duration();
  if (t < ease_s_) return eased(t, ease_s_);
  if (t > end - ease_s_) return clip_->duration() - eased(end - t, ease_s_);
  return t - ease_s_ / 2;
}

BodyPose ClipPlayback::pose(const skel::Skeleton& s, double t) const {
  BodyPose p = clip_->pose(s, clip_time(t));
  p.root = dem::from_rotation_translation(Eigen::Quaterniond::Identity(), offset_) * p.root;
  return p;
}

BodyAngles ClipPlayback::angles(double t) const {
  BodyAngles a = clip_->angles(clip_time(t));
  a.root_position += offset_;
  return a;
}

WithHands::WithHands(std::unique_ptr<Motion> body, std::unique_ptr<Motion> hands,
                     std::array<bool, 2> replace)
    : body_(std::move(body)), hands_(std::move(hands)), replace_(replace) {}

BodyPose WithHands::pose(const skel::Skeleton& s, double t) const {
  BodyPose p = body_->pose(s, t);
  if (!replace_[0] && !replace_[1]) return p;
  const BodyPose h = hands_->pose(s, t);
  for (const skel::Side side : {skel::Side::left, skel::Side::right}) {
    if (!replace_[static_cast<std::size_t>(side)]) continue;
    for (std::size_t k = 0; k < skel::kHandJointCount; ++k) {
      const auto hj = static_cast<skel::HandJoint>(k);
      if (hj == skel::HandJoint::wrist) continue;
      const skel::JointIndex j = skel::joint(side, hj);
      p.local[j] = h.local[j];
    }
  }
  return p;
}

BodyAngles WithHands::angles(double t) const {
  BodyAngles a = body_->angles(t);
  if (!replace_[0] && !replace_[1]) return a;
  const BodyAngles h = hands_->angles(t);
  for (std::size_t side = 0; side < 2; ++side) {
    if (replace_[side]) a.hands[side] = h.hands[side];
  }
  return a;
}

}  // namespace demtrack::sim
