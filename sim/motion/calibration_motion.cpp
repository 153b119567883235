#include "sim/motion/calibration_motion.hpp"

#include <algorithm>
#include <string>
#include <vector>

namespace demtrack::sim {
namespace {

using fusion::CalibrationStep;
using fusion::CalibrationStepKind;
using Key = KeyframeMotion::Key;

// The transition into a step's pose takes this share of the settle time,
// so the pose is held (not still arriving) when averaging starts.
constexpr double kTransitionShare = 0.8;

std::string step_name(const CalibrationStep& s) {
  switch (s.kind) {
    case CalibrationStepKind::body_n_pose: return "calibration_n_pose";
    case CalibrationStepKind::body_t_pose: return "calibration_t_pose";
    case CalibrationStepKind::hand_pose:
      return "calibration_" + std::string(fusion::to_string(s.hand_pose));
    case CalibrationStepKind::elbow_flexion: return "calibration_elbow_flexion";
    case CalibrationStepKind::mag_rotation: return "calibration_mag_rotation";
    case CalibrationStepKind::stand_still: return "calibration_stand_still";
  }
  return "calibration";
}

// The poses the magnetometer step passes through, in order (from and back
// to neutral_pose()): every arm segment turns about all three of its axes
// (elevation, forward swing, humeral and forearm twist, wrist), and the
// trainee turns on the spot and twists and bends the torso, so every
// sensor's readings cover a wide part of the field sphere.
std::vector<BodyAngles> mag_rotation_poses() {
  const BodyAngles n = neutral_pose();
  struct Pose {
    double heading, spine_twist, spine_flexion, spine_lateral;
    double elevation, azimuth, humeral_twist, elbow, forearm_twist, wrist_flexion, wrist_dev;
  };
  const Pose poses[] = {
      {0.0, 0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.2, 1.0, 0.6, 0.0},
      {1.2, -0.4, 0.3, 0.0, 0.0, 1.4, 0.6, 0.4, -1.0, -0.6, 0.3},
      {2.2, 0.0, 0.0, 0.25, 1.1, 0.7, -0.6, 0.9, 1.2, 0.4, -0.3},
      {1.0, 0.5, 0.4, -0.25, 0.0, 0.0, 0.8, 0.3, -1.2, -0.5, 0.2},
      {-0.6, -0.5, 0.2, 0.0, -0.8, 1.0, -0.8, 1.2, 0.8, 0.6, -0.2},
      {-1.4, 0.3, 0.0, 0.2, 0.4, -0.3, 0.4, 0.5, -0.8, -0.4, 0.3},
  };
  std::vector<BodyAngles> out;
  for (const Pose& p : poses) {
    BodyAngles a = n;
    a.heading = p.heading;
    a.spine = {p.spine_flexion, p.spine_lateral, p.spine_twist};
    for (auto& arm : a.arms) {
      arm.elevation = p.elevation;
      arm.azimuth = p.azimuth;
      arm.humeral_twist = p.humeral_twist;
      arm.elbow_flexion = p.elbow;
      arm.forearm_twist = p.forearm_twist;
      arm.wrist_flexion = p.wrist_flexion;
      arm.wrist_deviation = p.wrist_dev;
    }
    out.push_back(a);
  }
  return out;
}

// Appends a key at t, unless t does not advance (a zero-length phase).
void key(std::vector<Key>& keys, double t, const BodyAngles& a) {
  if (keys.empty() || t > keys.back().t) keys.push_back({t, a});
}

}  // namespace

BodyAngles calibration_step_pose(const CalibrationStep& step, const BodyAngles& before) {
  BodyAngles p = before;
  const BodyAngles neutral = neutral_pose();
  switch (step.kind) {
    case CalibrationStepKind::body_n_pose: p = neutral; break;
    case CalibrationStepKind::body_t_pose: {
      p = neutral;
      const anat::PostureAngles t = anat::t_pose();
      p.spine = t.spine;
      p.arms = t.arms;
      break;
    }
    case CalibrationStepKind::hand_pose:
      p.hands = {fusion::reference_hand(step.hand_pose), fusion::reference_hand(step.hand_pose)};
      break;
    case CalibrationStepKind::elbow_flexion: p.hands = neutral.hands; break;
    case CalibrationStepKind::mag_rotation:
    case CalibrationStepKind::stand_still: p = neutral; break;
  }
  return p;
}

std::unique_ptr<Session> calibration_prelude(const fusion::CalibrationPlan& plan) {
  auto session = std::make_unique<Session>();
  const BodyAngles neutral = neutral_pose();
  BodyAngles before = neutral;
  for (std::size_t i = 0; i < plan.steps.size(); ++i) {
    const CalibrationStep& step = plan.steps[i];
    const double d = std::max(0.0, step.duration_s);
    const double settle = std::clamp(step.settle_fraction, 0.0, 1.0) * d;
    const double end = std::clamp(step.end_fraction, 0.0, 1.0) * d;
    const bool last = i + 1 == plan.steps.size();
    const BodyAngles target = calibration_step_pose(step, before);
    std::vector<Key> keys;
    key(keys, 0.0, before);
    key(keys, kTransitionShare * settle, target);
    if (step.kind == CalibrationStepKind::elbow_flexion) {
      // Two flex/extend cycles filling the window, minimum-jerk between
      // the extremes, everything but the elbows held.
      BodyAngles flexed = target;
      for (auto& arm : flexed.arms) arm.elbow_flexion = kCalibrationElbowPeak;
      const double quarter = (end - settle) / 4.0;
      key(keys, settle, target);
      for (int k = 1; k <= 4; ++k) key(keys, settle + k * quarter, k % 2 == 1 ? flexed : target);
    }
    if (step.kind == CalibrationStepKind::mag_rotation) {
      // Through the poses and back to the step's pose, evenly over the
      // window, minimum-jerk between them.
      const std::vector<BodyAngles> poses = mag_rotation_poses();
      const double each = (end - settle) / static_cast<double>(poses.size() + 1);
      key(keys, settle, target);
      for (std::size_t k = 0; k < poses.size(); ++k)
        key(keys, settle + static_cast<double>(k + 1) * each, poses[k]);
      key(keys, end, target);
    }
    if (last) {
      key(keys, end, target);
      key(keys, d, neutral);
    }
    key(keys, d, target);
    session->add(std::make_unique<KeyframeMotion>(step_name(step), std::move(keys)), 0.0);
    before = last ? neutral : target;
  }
  if (plan.steps.empty()) {
    session->add(
        std::make_unique<KeyframeMotion>("calibration_none", std::vector<Key>{{0.0, neutral}}),
        0.0);
  }
  return session;
}

}  // namespace demtrack::sim
