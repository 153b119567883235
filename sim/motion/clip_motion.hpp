// Pieces for performing a recorded clip (e.g. a BVH import) as the
// simulated trainee: played from a standing start, moved on the floor,
// with the hands of another motion where the clip has no fingers.
//
// Time: s from the piece's start. Positions: world (ENU), m.
#pragma once

#include <Eigen/Core>
#include <array>
#include <memory>
#include <string>

#include "sim/motion/motion.hpp"

namespace demtrack::sim {

/// `clip` played at `offset` (added to the root position), starting and
/// ending still: its playback speed rises from 0 to 1 over the first
/// `ease_s` s and falls back to 0 over the last (minimum-jerk speed
/// profiles; each covers ease_s / 2 of the clip), so the piece's velocity
/// and acceleration start and end at zero and stay continuous — what a
/// cross-fade from or into a held pose needs to stay C². Every frame is
/// played. The clip's last pose is then held for `hold_s`, so the next
/// piece can fade in over that hold. ease_s is at most the clip's length
/// (a single frame is a held pose). With ease_s = hold_s = 0 it is the
/// clip itself. playback_end() = the clip's length + ease_s; duration() =
/// playback_end() + hold_s.
class ClipPlayback final : public Motion {
 public:
  ClipPlayback(std::shared_ptr<const Motion> clip, double ease_s, const Eigen::Vector3d& offset,
               double hold_s = 0);
  std::string_view name() const override { return clip_->name(); }
  double duration() const override;
  /// When the clip's last frame is reached, s from the piece's start.
  double playback_end() const;
  BodyPose pose(const skel::Skeleton& s, double t) const override;
  BodyAngles angles(double t) const override;
  /// The clip's own time (s) at piece time t.
  double clip_time(double t) const;

 private:
  std::shared_ptr<const Motion> clip_;
  double ease_s_;
  Eigen::Vector3d offset_;
  double hold_s_;
};

/// `body` with the hands of `hands` on the sides where `replace` is set
/// ([left, right]): every hand joint's local rotation but the wrist's
/// (the wrist is the hand segment's orientation, which the body motion
/// keeps) and the hand angles the glove sensors respond to.
class WithHands final : public Motion {
 public:
  WithHands(std::unique_ptr<Motion> body, std::unique_ptr<Motion> hands,
            std::array<bool, 2> replace);
  std::string_view name() const override { return body_->name(); }
  double duration() const override { return body_->duration(); }
  BodyPose pose(const skel::Skeleton& s, double t) const override;
  BodyAngles angles(double t) const override;

 private:
  std::unique_ptr<Motion> body_;
  std::unique_ptr<Motion> hands_;
  std::array<bool, 2> replace_;
};

}  // namespace demtrack::sim
