#include "fusion/frame_assembler.hpp"

#include <array>
#include <bit>
#include <cstdint>
#include <cstring>
#include <optional>
#include <utility>

#include "fusion/dem.hpp"
#include "fusion/fuser.hpp"
#include "fusion/glove_calibration.hpp"
#include "fusion/torso_share.hpp"
#include "fusion/yaw.hpp"

namespace demtrack::fusion {
namespace {

using Eigen::Quaterniond;
using Eigen::Vector3d;
using skel::JointIndex;

bool is_finger(JointIndex j) {
  if (j < skel::kBodyJointCount) return false;
  const auto h = static_cast<skel::HandJoint>((j - skel::kBodyJointCount) % skel::kHandJointCount);
  return h != skel::HandJoint::wrist && h != skel::HandJoint::palm;
}

skel::Side side_of(JointIndex j) {
  return (j - skel::kBodyJointCount) < skel::kHandJointCount ? skel::Side::left : skel::Side::right;
}

// The two axes of an elbow or a wrist as anat::set_arm turns them: the
// first fixed in the parent segment, the second in the segment itself.
std::optional<std::pair<Vector3d, Vector3d>> two_axes(const skel::Skeleton& s, JointIndex j) {
  using skel::BodyJoint;
  const Vector3d forward = Vector3d::UnitY();
  const Vector3d palmward = -Vector3d::UnitZ();
  const Vector3d& bone = s.info(j).bone_axis;
  for (const skel::Side side : {skel::Side::left, skel::Side::right}) {
    const bool left = side == skel::Side::left;
    if (j == skel::joint(left ? BodyJoint::left_forearm : BodyJoint::right_forearm)) {
      return std::pair{bone.cross(forward).normalized(), bone};  // flexion, pronation
    }
    if (j == skel::joint(side, skel::HandJoint::wrist)) {
      return std::pair{bone.cross(palmward).normalized(),
                       bone.cross(forward).normalized()};  // flexion, deviation
    }
  }
  return std::nullopt;
}

bool worse(PoseSource a, PoseSource b) { return static_cast<int>(a) > static_cast<int>(b); }

// Bitwise equality (so −0 ≠ +0 and NaN equals itself: a memo hit must
// reproduce the exact bits), each double compared as its 64-bit pattern.
bool same_bits(const double* a, const double* b, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    if (std::bit_cast<std::uint64_t>(a[i]) != std::bit_cast<std::uint64_t>(b[i])) return false;
  }
  return true;
}
bool same_bits(const Quaterniond& a, const Quaterniond& b) {
  return same_bits(a.coeffs().data(), b.coeffs().data(), 4);
}
bool same_bits(const Vector3d& a, const Vector3d& b) { return same_bits(a.data(), b.data(), 3); }
constexpr std::size_t kHandDoubles = sizeof(anat::HandAngles) / sizeof(double);
static_assert(sizeof(anat::HandAngles) == 20 * sizeof(double), "HandAngles: doubles only");
bool same_bits(const anat::HandAngles& a, const anat::HandAngles& b) {
  std::array<double, kHandDoubles> x{}, y{};
  std::memcpy(x.data(), &a, sizeof a);
  std::memcpy(y.data(), &b, sizeof b);
  return same_bits(x.data(), y.data(), kHandDoubles);
}

}  // namespace

std::array<Quaterniond, skel::kJointCount> neutral_pose(const skel::Skeleton& skeleton) {
  std::array<Quaterniond, skel::kJointCount> pose;
  pose.fill(Quaterniond::Identity());
  const anat::PostureAngles n = anat::n_pose();
  anat::set_spine(n.spine, pose);
  for (const skel::Side side : {skel::Side::left, skel::Side::right}) {
    anat::set_arm(skeleton, side, n.arms[static_cast<std::size_t>(side)], pose);
    anat::set_hand(skeleton, side, reference_hand(HandCalibrationPose::open), pose);
  }
  return pose;
}

FrameAssembler::FrameAssembler(const FuserConfig& config, const skel::Skeleton& skeleton)
    : skeleton_(skeleton),
      hips_position_(0.0, 0.0, skel::standing_hips_height(skeleton.measurements())),
      hold_ns_(config.degrade.hold_ns),
      decay_ns_(config.degrade.decay_ns),
      joint_limits_(config.joint_limits),
      limits_(default_joint_limits()) {
  imu_of_segment_.fill(-1);
  for (std::size_t i = 0; i < config.imus.size(); ++i) {
    imu_segment_.push_back(config.imus[i].segment);
    imu_of_segment_[config.imus[i].segment] = static_cast<int>(i);
  }
  for (const GloveBinding& g : config.gloves) glove_bound_[static_cast<std::size_t>(g.side)] = true;
  const JointIndex hips = skel::joint(skel::BodyJoint::hips);
  const JointIndex spine = skel::joint(skel::BodyJoint::spine);
  const JointIndex chest = skel::joint(skel::BodyJoint::chest);
  if (imu_of_segment_[hips] < 0) {
    if (imu_of_segment_[spine] >= 0) {
      torso_source_ = spine;
    } else if (imu_of_segment_[chest] >= 0) {
      torso_source_ = chest;
    }
  }

  neutral_ = neutral_pose(skeleton_);
  for (std::size_t j = 0; j < skel::kJointCount; ++j) {
    const auto axes = two_axes(skeleton_, static_cast<JointIndex>(j));
    const JointIndex parent = skeleton_.info(static_cast<JointIndex>(j)).parent;
    if (config.joint_heading_constraints && axes && imu_of_segment_[j] >= 0 &&
        parent != skel::kNoParent && imu_of_segment_[parent] >= 0) {
      two_axis_[j].emplace(axes->first, axes->second, config.joint_heading);
    }
  }
  for (std::size_t j = 0; j < skel::kJointCount; ++j) {
    held_[j].local = neutral_[j];
    limit_interior_[j] = limit_interior(limits_[j]);
  }
}

const Frame& FrameAssembler::assemble(const FrameInputs& in) {
  Frame& f = frame_;
  const std::int64_t t_ns = in.t_ns;
  f.t_ns = t_ns;
  ++f.seq;

  if (in.calibration != two_axis_calibration_) {
    two_axis_calibration_ = in.calibration;
    for (auto& filter : two_axis_) {
      if (filter) filter->forget();
    }
  }

  // Segments driven by an IMU (the last valid binding of a segment wins).
  std::array<const FrameInputs::Segment*, skel::kJointCount> seg{};
  for (std::size_t i = 0; i < in.imus.size() && i < imu_segment_.size(); ++i) {
    if (in.imus[i].valid) seg[imu_segment_[i]] = &in.imus[i];
  }

  // Finger rotations at the frame time and a little earlier for the
  // rates. set_hand writes every joint of its side that is read below
  // (the fingers), so the arrays need no reset between frames.
  std::array<bool, 2> has_now{false, false}, has_before{false, false};
  std::array<PoseSource, 2> hand_source{PoseSource::invalid, PoseSource::invalid};
  for (const skel::Side side : {skel::Side::left, skel::Side::right}) {
    const auto k = static_cast<std::size_t>(side);
    const FrameInputs::Hand& h = in.hands[k];
    if (h.now) {
      if (h.before) {
        // When the frame period equals the rate step, the earlier angles
        // are often exactly last frame's: reuse its rotations.
        if (last_now_valid_[k] && same_bits(*h.before, last_now_angles_[k])) {
          std::swap(hand_before_[k], hand_now_[k]);
        } else {
          anat::set_hand(skeleton_, side, *h.before, hand_before_[k]);
        }
        has_before[k] = true;
      }
      anat::set_hand(skeleton_, side, *h.now, hand_now_[k]);
      last_now_angles_[k] = *h.now;
      has_now[k] = true;
      hand_source[k] = h.source;
    }
    last_now_valid_[k] = has_now[k];
  }

  // The untracked trunk below a tracked spine or chest (torso_share.hpp).
  const JointIndex hips = skel::joint(skel::BodyJoint::hips);
  const JointIndex spine = skel::joint(skel::BodyJoint::spine);
  std::optional<TorsoShare> torso;
  if (torso_source_ != skel::kNoParent && seg[torso_source_]) {
    const FrameInputs::Segment& t = *seg[torso_source_];
    torso = share_torso(t.q, t.omega, torso_source_ != spine);
  }

  // Walk the skeleton parents first.
  std::array<Quaterniond, skel::kJointCount> world_q;
  std::array<Vector3d, skel::kJointCount> world_omega;
  std::array<Vector3d, skel::kJointCount> world_t;  // translation of js.world
  for (const JointIndex j : skeleton_.kinematic_order()) {
    const skel::JointInfo& info = skeleton_.info(j);
    JointState& js = f.joints[j];
    const bool root = info.parent == skel::kNoParent;
    const Quaterniond parent_q = root ? Quaterniond::Identity() : world_q[info.parent];
    const Vector3d parent_omega = root ? Vector3d::Zero() : world_omega[info.parent];

    Quaterniond local = Quaterniond::Identity();
    Vector3d omega_rel = Vector3d::Zero();  // parent frame
    PoseSource source = PoseSource::fixed;
    bool tracked_by_design = false;
    bool rate_valid = true;

    const bool shared =
        torso_source_ != skel::kNoParent && (j == hips || (j == spine && torso_source_ != spine));
    if (shared) {
      tracked_by_design = true;
      if (torso) {
        local = j == hips ? torso->hips_local : torso->spine_local;
        omega_rel = j == hips ? torso->hips_omega : torso->spine_omega;
        source = seg[torso_source_]->source;
      }
    } else if (imu_of_segment_[j] >= 0) {
      tracked_by_design = true;
      if (seg[j]) {
        Quaterniond q = seg[j]->q;
        Vector3d omega = seg[j]->omega;
        if (two_axis_[j]) {
          // The parent's correction first (on both), then this joint's own.
          const double base = heading_applied_[info.parent];
          const Quaterniond base_turn = yaw(base);
          const double own =
              seg[info.parent]
                  ? two_axis_[j]->update(t_ns, base_turn * seg[info.parent]->q, base_turn * q,
                                         (omega - seg[info.parent]->omega).norm())
                  : two_axis_[j]->correction();
          heading_applied_[j] = base + own;
          const Quaterniond turn = yaw(heading_applied_[j]);
          q = turn * q;
          omega = turn * omega;
        }
        local = (parent_q.conjugate() * q).normalized();
        omega_rel = parent_q.conjugate() * (omega - parent_omega);
        source = seg[j]->source;
      }
    } else if (is_finger(j) && glove_bound_[static_cast<std::size_t>(side_of(j))]) {
      tracked_by_design = true;
      const auto k = static_cast<std::size_t>(side_of(j));
      if (has_now[k]) {
        local = hand_now_[k][j];
        source = hand_source[k];
        if (has_before[k]) {
          omega_rel = dem::log_rot(local * hand_before_[k][j].conjugate()) /
                      (static_cast<double>(kFingerRateStep) * 1e-9);
        } else {
          rate_valid = false;
        }
      }
    }
    // A tracked joint is only as fresh as its parent's value too.
    if (tracked_by_design && source != PoseSource::fixed && !root &&
        worse(f.joints[info.parent].flags.source, source) &&
        f.joints[info.parent].flags.source != PoseSource::fixed) {
      source = f.joints[info.parent].flags.source;
    }

    if (tracked_by_design && source == PoseSource::fixed) {
      // No data for this frame: hold, decay, invalidate.
      Held& h = held_[j];
      const std::int64_t age = h.ever ? t_ns - h.good_ns : hold_ns_ + decay_ns_ + 1;
      omega_rel = Vector3d::Zero();
      rate_valid = false;
      if (age <= hold_ns_) {
        local = h.local;
        source = PoseSource::held;
      } else if (age <= hold_ns_ + decay_ns_) {
        const double w = static_cast<double>(age - hold_ns_) / static_cast<double>(decay_ns_);
        local = h.local.slerp(w, neutral_[j]).normalized();
        source = PoseSource::decaying;
      } else {
        local = neutral_[j];
        source = PoseSource::invalid;
      }
    } else if (tracked_by_design) {
      held_[j].local = local;
      held_[j].good_ns = t_ns;
      held_[j].ever = true;
    }

    // Limit, local pose, DEM and rates: a pure function of (local,
    // omega_rel) per joint, so a repeat of last frame's inputs (joints at
    // rest, held or untracked) reuses last frame's result bit for bit.
    bool limited = false;
    LocalMemo& memo = memo_[j];
    if (memo.set && same_bits(memo.in_local, local) && same_bits(memo.in_omega, omega_rel)) {
      limited = memo.limited;
      local = memo.local;
      js.local = memo.sigma;
      js.pose = memo.pose;
      js.twist = memo.twist;
      js.rates = memo.rates;
    } else {
      const Quaterniond in_local = local;
      const Vector3d in_omega = omega_rel;
      if (joint_limits_ && tracked_by_design && !root) {
        const LimitResult lr = apply_limit(local, info.bone_axis, limits_[j], limit_interior_[j]);
        limited = lr.active;
        local = lr.rotation;
      }
      const bool finite = local.coeffs().allFinite();
      if (!finite) {  // belt and braces: never emit NaN
        local = neutral_[j];
        omega_rel = Vector3d::Zero();
        source = PoseSource::invalid;
        rate_valid = false;
      }
      // The root's offset in the world: the hips stand at the body's
      // standing height (frame.hpp), the one place every output takes it from.
      const Vector3d offset = root ? Vector3d(info.rest_offset + hips_position_) : info.rest_offset;
      js.local = dem::from_rotation_translation(local, offset);
      js.pose = dem::log(js.local);
      js.twist.ang = omega_rel;
      js.twist.lin = -omega_rel.cross(offset);  // ṫ = 0: segment lengths are fixed
      js.rates = dem::dem_rates_from_spatial_twist(js.pose, js.twist);
      if (finite) {
        memo = {in_local, in_omega, local, limited, true, js.local, js.pose, js.twist, js.rates};
      } else {
        memo.set = false;  // the reset also changes the flags: always take this path
      }
    }

    world_q[j] = (parent_q * local).normalized();
    world_omega[j] = parent_omega + parent_q * omega_rel;

    js.world = root ? js.local : f.joints[info.parent].world * js.local;
    js.angular_velocity_world = world_omega[j];
    world_t[j] = dem::translation(js.world);
    if (root) {
      js.velocity_world = Vector3d::Zero();
    } else {
      const Vector3d r = world_t[j] - world_t[info.parent];
      js.velocity_world = f.joints[info.parent].velocity_world + parent_omega.cross(r);
    }
    const bool valid = source != PoseSource::invalid;
    js.flags.source = source;
    js.flags.orientation_valid = valid;
    js.flags.orientation_tracked = source == PoseSource::exact ||
                                   source == PoseSource::interpolated ||
                                   source == PoseSource::predicted;
    js.flags.angular_velocity_valid = valid && rate_valid;
    js.flags.linear_velocity_valid = js.flags.angular_velocity_valid &&
                                     (root || f.joints[info.parent].flags.linear_velocity_valid);
    js.flags.limit_active = limited;
  }
  return f;
}

}  // namespace demtrack::fusion
