// The guided calibration as an explicit sequence of timed steps, run in
// the pipeline's clock: a static body pose (N-pose or T-pose: sensor-to-
// segment offsets and heading reset; after a second, different static
// pose the mountings are solved from both, see mounting_calibration.hpp),
// the glove poses (open, grip, fist,
// spread: per-sensor response curves and cross-coupling), and optionally a
// functional step (flex and extend both elbows: the elbow flexion axis
// refines each forearm IMU's mounting).
//
// The same plan drives `demtrack calibrate` (a person follows the
// instructions), the daemon's automatic calibration of a simulated
// trainee (sim/ performs the plan's motions at the same times) and replay
// (the recording's "calibration started" event restarts it at the same
// tick), so the result is identical in all three.
//
// Per step: samples are averaged over the middle of the step (from
// settle_fraction to end_fraction of its duration), so the transitions
// between poses are not captured; the step's result is applied to the
// fuser when the step ends.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "fusion/elbow_axis_calibration.hpp"
#include "fusion/fuser.hpp"
#include "fusion/glove_calibration.hpp"
#include "fusion/mounting_calibration.hpp"

namespace demtrack::fusion {

enum class CalibrationStepKind : std::uint8_t {
  body_n_pose = 0,  ///< arms hanging, palms in, facing forward
  body_t_pose,      ///< arms horizontal sideways, palms down, facing forward
  hand_pose,        ///< hold `hand_pose` with both hands (gloves)
  elbow_flexion,    ///< flex and extend both elbows, upper arms still (functional)
  /// Turn the arms through many orientations (raise, swing forward, twist
  /// the forearms and hands, turn the torso): a hard-iron sphere fit per
  /// 9D IMU over the step's window (orientation_mag_calibration.hpp).
  mag_rotation,
  /// Stand still, arms hanging: nothing is measured from the step itself;
  /// the orientation filters detect rest and estimate each gyro's bias
  /// before a motion step needs it (until then a bias of ~0.5 °/s turns
  /// the headings the motion step and the first static pose see).
  stand_still,
};

struct CalibrationStep {
  CalibrationStepKind kind = CalibrationStepKind::body_n_pose;
  HandCalibrationPose hand_pose = HandCalibrationPose::open;  ///< hand_pose steps only
  double duration_s = 2.0;
  double settle_fraction = 0.3;  ///< averaging starts here (fraction of the duration)
  double end_fraction = 0.8;     ///< and ends here
  std::string instruction;       ///< what to tell the trainee, one sentence
};

struct CalibrationPlan {
  /// The plan's name, which names() / named() map back to the same steps
  /// (recordings store it, so a replay runs the very plan): "standard",
  /// "two-pose" or "full", with "+functional" when the elbow step is in.
  /// Empty for a plan built by hand.
  std::string name;
  std::vector<CalibrationStep> steps;
  /// N-pose 4 s, open / grip / fist / spread 1.2 s each, then (with
  /// `functional`) elbow flexion 4 s. With `two_pose`, a T-pose of 4 s
  /// comes first: the N-pose then fixes every arm IMU's mounting from
  /// gravity in both poses (its rotation about the vertical included,
  /// which the N-pose alone leaves to the magnetometer), and the heading
  /// per IMU; the hand poses and the elbow step still follow the N-pose.
  static CalibrationPlan standard(bool functional = false, bool two_pose = false);
  /// The most complete plan: standing still 3 s (gyro biases at rest),
  /// magnetometer rotations 10 s, then standard(functional, two_pose =
  /// true). Every 9D IMU's hard iron is removed before the static poses
  /// measure headings.
  static CalibrationPlan full(bool functional = false);
  /// The plan called `name` (see `name`), nullopt for another name.
  static std::optional<CalibrationPlan> named(std::string_view name);
  /// The base names ("standard", "two-pose", "full"), each also with
  /// "+functional".
  static const std::vector<std::string_view>& base_names();
  double duration_s() const;
};

enum class CalibrationStatus : std::uint8_t { running = 0, done, failed };
std::string_view to_string(CalibrationStatus s);

class CalibrationProcedure {
 public:
  CalibrationProcedure(CalibrationPlan plan, std::int64_t start_ns);

  /// Called at every output tick (t_ns increasing) before the frame is
  /// computed: averages what the step needs from the fuser's newest
  /// samples and applies each step's result when it ends.
  CalibrationStatus update(Fuser& fuser, std::int64_t t_ns);

  CalibrationStatus status() const { return status_; }
  const CalibrationPlan& plan() const { return plan_; }
  std::int64_t start_ns() const { return start_ns_; }
  /// Index of the current step (plan().steps.size() when finished).
  std::size_t step() const { return step_; }
  /// Fraction of the current step done, 0..1.
  double step_progress(std::int64_t t_ns) const;
  /// Problems met so far ("glove right: no samples during 'fist'",
  /// "imu 3: no data at the N-pose"); a failed step does not stop the
  /// others, the status ends `failed` if any step failed.
  const std::vector<std::string>& messages() const { return messages_; }
  /// What a step could not refine, which the calibration stands without
  /// (a hard-iron fit not trusted, a mounting left at its single-pose
  /// value): worth telling, not a failure.
  const std::vector<std::string>& notes() const { return notes_; }
  /// What the functional elbow step did to a side's forearm IMU (once
  /// the step has ended); nullopt when the plan has no such step or the
  /// side could not be refined (see messages()).
  std::optional<ElbowRefinement> elbow_refinement(skel::Side side) const;
  /// What the last multi-pose mounting solve did, one entry per IMU
  /// binding (empty until a second static body pose has ended).
  const std::vector<MultiPoseImuResult>& mounting_refinement() const;
  /// Per IMU binding, the hard-iron fit of the last mag_rotation step
  /// (nullopt: no such step yet, not 9D, or not trusted, see notes()).
  const std::vector<std::optional<MagSphere>>& mag_calibration() const;

 private:
  CalibrationPlan plan_;
  std::int64_t start_ns_ = 0;
  std::size_t step_ = 0;
  CalibrationStatus status_ = CalibrationStatus::running;
  std::vector<std::string> messages_;
  std::vector<std::string> notes_;
  void finish_mag(Fuser& fuser, const CalibrationStep& step);
  struct Impl;
  std::shared_ptr<Impl> impl_;  // per-step accumulators
};

}  // namespace demtrack::fusion
