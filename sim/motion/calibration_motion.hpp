// The motions a trainee performs for a calibration plan, timed exactly as
// the plan: step i starts at the sum of the durations before it (s from
// the prelude's start), the same boundaries fusion::CalibrationProcedure
// uses, so a simulated trainee and the procedure agree on every step.
//
// Per step (one Session piece, named after the step):
//   body_n_pose    neutral_pose() (anat::n_pose() arms, relaxed hands)
//   body_t_pose    anat::t_pose() arms (out sideways, palms down)
//   hand_pose      fusion::reference_hand(pose) on both hands, arms held
//                  in the last body pose
//   elbow_flexion  both elbows flex to ~110° and back twice, upper arms,
//                  forearm twist and hands still
//   mag_rotation   from neutral_pose() through six poses that turn every
//                  arm segment about all its axes while the trainee turns
//                  on the spot (±~120°) and twists the torso, and back
// Each step moves from the previous pose into its own with a minimum-jerk
// transition that ends before the step's averaging window
// (settle_fraction), and holds it to the end; the last step returns to
// neutral_pose() after its window (end_fraction), so a session can follow
// (Session::add with a blend).
#pragma once

#include <memory>

#include "fusion/calibration_procedure.hpp"
#include "sim/motion/motion.hpp"

namespace demtrack::sim {

/// Peak elbow flexion of the functional step, rad (≈ 110°).
inline constexpr double kCalibrationElbowPeak = 1.92;

/// The pose a step asks for, given the body pose held before it (for the
/// arms of hand poses). For elbow_flexion: the pose at its start and end.
BodyAngles calibration_step_pose(const fusion::CalibrationStep& step, const BodyAngles& before);

/// The whole prelude; its duration() is plan.duration_s(). An empty plan
/// gives a neutral pose of zero length.
std::unique_ptr<Session> calibration_prelude(const fusion::CalibrationPlan& plan);

}  // namespace demtrack::sim
