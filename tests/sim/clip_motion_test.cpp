// A clip performed by the simulated trainee: eased in from the
// calibration prelude, looped with a cross-fade, hands from the scripted
// sessions where the clip has no fingers — all without a velocity or
// acceleration jump the simulated IMUs would see.
#include "sim/motion/clip_motion.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "sim/bvh/bvh_joint_names.hpp"
#include "sim/motion/ground_truth.hpp"
#include "sim/motion/motion_library.hpp"
#include "sim/trainee/simulated_trainee.hpp"
#include "tests/sim/bvh_test_clips.hpp"

namespace demtrack::sim {
namespace {

using test::Role;
using BJ = skel::BodyJoint;

const skel::Skeleton& skeleton() {
  static const skel::Skeleton s = skel::Skeleton::from_measurements({});
  return s;
}

// A 30 fps clip of `frames` frames (3 s by default; arms down, _L/_R
// names) whose arms and trunk swing smoothly, the hips walking forward.
std::shared_ptr<const BvhMotion> swinging_clip(std::size_t frames = 91) {
  const test::Naming names = {
      {Role::hips, "Hips"},           {Role::lower_back, "Spine"},    {Role::chest, "Chest"},
      {Role::l_collar, "Shoulder_L"}, {Role::l_upper, "UpperArm_L"},  {Role::l_fore, "LowerArm_L"},
      {Role::l_hand, "Hand_L"},       {Role::r_collar, "Shoulder_R"}, {Role::r_upper, "UpperArm_R"},
      {Role::r_fore, "LowerArm_R"},   {Role::r_hand, "Hand_R"}};
  constexpr double kFps = 30;
  const test::Clip clip =
      test::make_clip(names, test::Rest::arms_down, frames, 1 / kFps,
                      [](std::size_t k, std::size_t j, std::size_t c) {
                        const double t = static_cast<double>(k) / kFps;
                        if (j == 0)
                          return c == 2 ? 40.0 * t : 0.0;  // hips: 0.4 m/s forward (BVH +Z)
                        return (10.0 + 5.0 * static_cast<double>(j % 3)) *
                               std::sin(1.7 * t + static_cast<double>(j + c));
                      });
  BvhError e;
  const auto f = parse_bvh(clip.text, e);
  EXPECT_TRUE(f) << e.to_string();
  BvhImportOptions o;
  o.metres_per_unit = std::nullopt;
  o.start_at_origin = true;
  std::string error;
  std::shared_ptr<const BvhMotion> m =
      BvhMotion::create(*f, auto_joint_map(*f).map, skeleton(), o, error);
  EXPECT_TRUE(m) << error;
  return m;
}

// The standard station's trainee, on the standard calibration plan, then
// performing the swinging clip.
TraineeConfig swinging_clip_session(std::uint64_t seed) {
  TraineeConfig c = TraineeConfig::standard_station(seed);
  c.calibration = fusion::CalibrationPlan::standard();
  const auto clip = swinging_clip();
  c.clip = clip;
  c.clip_drives_fingers = clip->drives_fingers();
  return c;
}

TEST(ClipPlayback, EasesInAndOutAndPlaysEveryFrame) {
  const auto clip = swinging_clip();
  const double d = clip->duration();
  const ClipPlayback p(clip, 1.0, Eigen::Vector3d(1, 2, 0), 0.7);
  EXPECT_DOUBLE_EQ(p.playback_end(), d + 1.0);
  EXPECT_DOUBLE_EQ(p.duration(), d + 1.7);
  EXPECT_EQ(p.clip_time(-1), 0.0);
  EXPECT_EQ(p.clip_time(0), 0.0);
  EXPECT_DOUBLE_EQ(p.clip_time(1.0), 0.5);
  EXPECT_DOUBLE_EQ(p.clip_time(2.0), 1.5);
  EXPECT_DOUBLE_EQ(p.clip_time(d), d - 0.5);
  EXPECT_DOUBLE_EQ(p.clip_time(d + 1.0), d);  // the last frame, then held
  EXPECT_DOUBLE_EQ(p.clip_time(d + 1.5), d);
  // Speed 0 → 1 → 0 with no jump in speed or its rate at the eases' ends.
  constexpr double h = 1e-4;
  const auto speed = [&](double t) { return (p.clip_time(t + h) - p.clip_time(t - h)) / (2 * h); };
  EXPECT_NEAR(speed(h), 0.0, 1e-6);
  EXPECT_NEAR(speed(1.0), 1.0, 1e-6);
  EXPECT_NEAR((speed(1.0 + h) - speed(1.0 - h)) / (2 * h), 0.0, 1e-3);
  EXPECT_NEAR(speed(d), 1.0, 1e-6);
  EXPECT_NEAR((speed(d + h) - speed(d - h)) / (2 * h), 0.0, 1e-3);
  EXPECT_NEAR(speed(d + 1.0 - h), 0.0, 1e-6);
  EXPECT_NEAR(p.angles(0.3).root_position.x(), clip->angles(p.clip_time(0.3)).root_position.x() + 1,
              1e-12);
}

TEST(WithHands, TheHandsOfTheOtherMotion) {
  const auto clip = swinging_clip();
  auto hands = make_session(4, 5.0);
  const Motion& scripted = *hands;
  const BodyPose want = scripted.pose(skeleton(), 2.0);
  const BodyAngles want_a = scripted.angles(2.0);
  const WithHands m(std::make_unique<ClipPlayback>(clip, 0.0, Eigen::Vector3d::Zero()),
                    std::move(hands), {true, false});
  const BodyPose p = m.pose(skeleton(), 2.0);
  const BodyPose c = clip->pose(skeleton(), 2.0);
  const skel::JointIndex l_index = skel::joint(skel::Side::left, skel::HandJoint::index_proximal);
  const skel::JointIndex r_index = skel::joint(skel::Side::right, skel::HandJoint::index_proximal);
  const skel::JointIndex l_wrist = skel::joint(skel::Side::left, skel::HandJoint::wrist);
  EXPECT_TRUE(p.local[l_index].isApprox(want.local[l_index]));
  EXPECT_TRUE(p.local[r_index].isApprox(c.local[r_index]));
  EXPECT_TRUE(p.local[l_wrist].isApprox(c.local[l_wrist]));  // the clip's hand segment
  EXPECT_EQ(m.angles(2.0).hands[0].fingers[0].mcp_flexion, want_a.hands[0].fingers[0].mcp_flexion);
}

TEST(TraineeWithClip, NoAccelerationJumpIntoTheClipOrAtItsLoop) {
  const TraineeConfig c = swinging_clip_session(3);
  SimulatedTrainee trainee(c);
  std::vector<Packet> out;
  const double prelude = c.calibration->duration_s();
  const double d = c.clip->duration();
  // A hold of the cross-fade's length after the prelude, then the clip
  // fades in over it; the second performance fades in over the hold of the
  // first's last pose, which follows the whole clip and its ease-out.
  const double loop_start = prelude + d + 1.0;
  trainee.advance(static_cast<std::int64_t>((loop_start + 2.0) * 1e9), out);
  const auto timeline = dynamic_cast<const Session&>(trainee.motion()).timeline();
  ASSERT_GE(timeline.size(), 4U);
  EXPECT_NEAR(timeline[1].first, prelude, 1e-12);
  EXPECT_NEAR(timeline[2].first, prelude, 1e-12);
  EXPECT_NEAR(timeline[3].first, loop_start, 1e-9);
  for (const BJ j : {BJ::left_forearm, BJ::right_upper_arm, BJ::chest, BJ::spine}) {
    const skel::JointIndex i = skel::joint(j);
    const auto world = [&](double t) {
      return world_poses(trainee.motion(), skeleton(), t)[i].real;
    };
    EXPECT_LT(test::acceleration_jump_ratio(world, prelude - 0.5, prelude + 1.5), 0.1)
        << skel::joint_name(i) << " into the clip";
    EXPECT_LT(test::acceleration_jump_ratio(world, loop_start - 0.5, loop_start + 1.5), 0.1)
        << skel::joint_name(i) << " at the loop";
  }
  // The loop goes on from where the walk got to (no slide back).
  const double x0 = trainee.motion().angles(loop_start - 0.01).root_position.y();
  const double x1 = trainee.motion().angles(loop_start + 1.01).root_position.y();
  EXPECT_GT(x1, x0);
  // Fingers: the glove's scripted motion, moving.
  const skel::JointIndex index = skel::joint(skel::Side::right, skel::HandJoint::index_proximal);
  double turned = 0;
  for (int k = 0; 0.25 * k < d; ++k) {
    const double t = prelude + 0.25 * k;
    turned = std::max(
        turned, trainee.motion()
                    .pose(skeleton(), t)
                    .local[index]
                    .angularDistance(trainee.motion().pose(skeleton(), prelude).local[index]));
  }
  EXPECT_GT(turned, 0.05);
}

// Clips shorter than the cross-fade — a single frame, a tenth of a
// second, a little over the fade — are performed again and again like any
// other: the session moves on by at least a fade per performance (it once
// stood still and grew without end, or jumped between overlapping fades).
TEST(TraineeWithClip, ClipsShorterThanTheFadeLoopSmoothly) {
  for (const std::size_t frames : {1U, 4U, 34U}) {
    TraineeConfig c = swinging_clip_session(5);
    c.clip = swinging_clip(frames);
    SimulatedTrainee trainee(c);
    std::vector<Packet> out;
    const double prelude = c.calibration->duration_s();
    const double end = prelude + 6.0;
    trainee.advance(static_cast<std::int64_t>(end * 1e9), out);
    const auto& session = dynamic_cast<const Session&>(trainee.motion());
    const auto timeline = session.timeline();
    ASSERT_GE(timeline.size(), 4U) << frames << " frames";
    for (std::size_t k = 3; k < timeline.size(); ++k) {
      EXPECT_GE(timeline[k].first - timeline[k - 1].first, 1.0 - 1e-9) << frames << " frames";
    }
    const skel::JointIndex i = skel::joint(BJ::right_forearm);
    const auto world = [&](double t) {
      return world_poses(trainee.motion(), skeleton(), t)[i].real;
    };
    if (frames == 1) {  // a pose: held through every performance
      EXPECT_LT(world(timeline[3].first + 0.3).angularDistance(world(end)), 1e-9);
    } else {
      EXPECT_LT(
          test::acceleration_jump_ratio(world, timeline[3].first - 0.5, timeline[3].first + 1.5),
          0.1)
          << frames << " frames";
    }
  }
}

TEST(TraineeWithClip, HoldsTheLastCalibrationPoseThroughItsWindow) {
  // The daemon averages each hand pose over its window; a clip fading in
  // before the window ends would move the hands the glove calibration is
  // fitted from.
  const TraineeConfig c = swinging_clip_session(4);
  SimulatedTrainee trainee(c);
  std::vector<Packet> out;
  trainee.advance(static_cast<std::int64_t>((c.calibration->duration_s() + 2.0) * 1e9), out);
  const fusion::CalibrationStep& last = c.calibration->steps.back();
  ASSERT_EQ(last.kind, fusion::CalibrationStepKind::hand_pose);
  const double start = c.calibration->duration_s() - last.duration_s;
  const anat::HandAngles want = fusion::reference_hand(last.hand_pose);
  for (int k = 0; k <= 10; ++k) {
    const double f = last.settle_fraction + 0.1 * k * (last.end_fraction - last.settle_fraction);
    const BodyAngles a = trainee.motion().angles(start + f * last.duration_s);
    for (const anat::HandAngles& h : a.hands) {
      EXPECT_NEAR(h.fingers[0].spread, want.fingers[0].spread, 1e-9) << "at " << f;
      EXPECT_NEAR(h.thumb.cmc_abduction, want.thumb.cmc_abduction, 1e-9) << "at " << f;
    }
  }
}

}  // namespace
}  // namespace demtrack::sim
