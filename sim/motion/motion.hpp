// Ground-truth motion of a simulated trainee: anatomical angles over time,
// turned into skeleton poses. Motions are keyframed with minimum-jerk
// transitions (smooth position, velocity and acceleration, as human
// point-to-point movements are) and composed into sessions whose pieces
// are cross-faded by ScLERP of every joint's pose.
//
// Time: seconds from the start of the motion. World frame: ENU, metres.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "fusion/anatomy.hpp"
#include "fusion/dem.hpp"
#include "fusion/skeleton.hpp"

namespace demtrack::sim {

/// Every degree of freedom the simulator drives.
struct BodyAngles {
  Eigen::Vector3d root_position{0.0, 0.0, 0.95};  ///< hips in the world (ENU), m
  double heading = 0;  ///< rad about world up; 0 = body +y (forward) facing north
  anat::SpineAngles spine;
  std::array<anat::ArmAngles, 2> arms;    ///< [left, right]
  std::array<anat::HandAngles, 2> hands;  ///< [left, right]
};

/// Component-wise a + s (b − a) of every angle and the root position.
BodyAngles lerp(const BodyAngles& a, const BodyAngles& b, double s);

/// Standing relaxed: arms hanging, palms towards the thighs, fingers
/// slightly curled.
BodyAngles neutral_pose();

/// The skeleton pose of a set of angles: root = hips pose in the world,
/// local[j] = joint j's rotation relative to its parent (identity = T-pose).
struct BodyPose {
  dem::DualQuat root;
  std::array<Eigen::Quaterniond, skel::kJointCount> local;
};
BodyPose to_pose(const skel::Skeleton& s, const BodyAngles& a);

/// The minimum-jerk profile 10τ³ − 15τ⁴ + 6τ⁵ for τ clamped to [0, 1].
double minimum_jerk(double tau);

class Motion {
 public:
  virtual ~Motion() = default;
  virtual std::string_view name() const = 0;
  /// Length in s; pose(t) holds the last pose beyond it.
  virtual double duration() const = 0;
  virtual BodyPose pose(const skel::Skeleton& s, double t) const = 0;
  /// The anatomical angles at time t (what glove sensors respond to).
  virtual BodyAngles angles(double t) const = 0;
};

/// Small physiological sway added to a motion (rad, Hz, rad).
struct Sway {
  double amplitude = 0;  ///< rad, per arm joint angle
  double frequency = 0;  ///< Hz
  double phase = 0;      ///< rad
};

/// Keyframes of BodyAngles, minimum-jerk between neighbours, plus an
/// optional small physiological sway (sums of slow sinusoids, rad).
class KeyframeMotion final : public Motion {
 public:
  struct Key {
    double t = 0;  ///< s, strictly increasing, first at 0
    BodyAngles angles;
  };
  KeyframeMotion(std::string name, std::vector<Key> keys, Sway sway = {});
  std::string_view name() const override { return name_; }
  double duration() const override { return keys_.back().t; }
  BodyPose pose(const skel::Skeleton& s, double t) const override;
  /// The angles at time t (before conversion to a pose).
  BodyAngles angles(double t) const override;

 private:
  std::string name_;
  std::vector<Key> keys_;
  Sway sway_;
};

/// Motions one after another, each cross-faded into the next.
class Session final : public Motion {
 public:
  /// Appends `m`; it starts `blend` s before the previous one ends (0 for
  /// the first), and the pose crossfades by ScLERP over that overlap.
  void add(std::unique_ptr<Motion> m, double blend);
  std::string_view name() const override { return "session"; }
  double duration() const override;
  BodyPose pose(const skel::Skeleton& s, double t) const override;
  /// Angles blend linearly over an overlap (poses blend by ScLERP; for the
  /// single-axis finger joints the two agree exactly).
  BodyAngles angles(double t) const override;
  /// Pieces with their start times (s), for logs and tests.
  std::vector<std::pair<double, std::string_view>> timeline() const;
  /// Forgets the pieces no time ≥ t needs (those that ended, blend
  /// included, at or before t), keeping the others' start times, so an
  /// endless session stays bounded in memory. pose()/angles() before the
  /// first kept piece then hold its first pose. Returns how many went.
  std::size_t drop_before(double t);

 private:
  struct Piece {
    std::unique_ptr<Motion> motion;
    double start;
    double blend;
  };
  /// The piece playing at t, and the one it blends from (or null).
  std::pair<const Piece*, const Piece*> at(double t) const;
  std::vector<Piece> pieces_;
};

/// Per-joint ScLERP of the local rotations and of the root pose.
BodyPose blend(const BodyPose& a, const BodyPose& b, double w);

}  // namespace demtrack::sim
