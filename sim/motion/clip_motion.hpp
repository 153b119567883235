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

/// `clip` played at `offset` (added to the root position), starting
/// still: its first pose is held at t = 0 and its playback speed rises
/// from 0 to 1 over the first `ease_in_s` s (minimum-jerk speed profile),
/// so the piece's velocity and acceleration start at zero and stay
/// continuous — what a cross-fade from a held pose needs to stay C².
/// With ease_in_s = 0 it is the clip itself. duration() = the clip's +
/// ease_in_s / 2.
class ClipPlayback final : public Motion {
 public:
  ClipPlayback(std::shared_ptr<const Motion> clip, double ease_in_s, const Eigen::Vector3d& offset);
  std::string_view name() const override { return clip_->name(); }
  double duration() const override;
  BodyPose pose(const skel::Skeleton& s, double t) const override;
  BodyAngles angles(double t) const override;
  /// The clip's own time (s) at piece time t.
  double clip_time(double t) const;

 private:
  std::shared_ptr<const Motion> clip_;
  double ease_in_s_;
  Eigen::Vector3d offset_;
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
