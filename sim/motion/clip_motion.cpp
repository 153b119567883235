#include "sim/motion/clip_motion.hpp"

#include <algorithm>
#include <cmath>

namespace demtrack::sim {

ClipPlayback::ClipPlayback(std::shared_ptr<const Motion> clip, double ease_in_s,
                           const Eigen::Vector3d& offset)
    : clip_(std::move(clip)), ease_in_s_(std::max(0.0, ease_in_s)), offset_(offset) {}

double ClipPlayback::duration() const { return clip_->duration() + ease_in_s_ / 2; }

double ClipPlayback::clip_time(double t) const {
  if (!(t > 0)) return 0;
  if (t >= ease_in_s_) return t - ease_in_s_ / 2;
  // Speed minimum_jerk(t/L); its integral L s⁴ (5/2 − 3 s + s²) reaches
  // L/2 at s = 1, where the speed is 1 with zero derivative.
  const double s = t / ease_in_s_;
  return ease_in_s_ * s * s * s * s * (2.5 + s * (-3.0 + s));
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
