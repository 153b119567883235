#include "daemon/station/calibration_status.hpp"

#include <numbers>
#include <utility>

namespace demtrack::daemon {

namespace {

// Per IMU binding, what the ended plan left: calibrated or not, and the
// multi-pose mounting solve's residual as its quality figure.
std::vector<CalibrationSegmentStatus> calibration_segments(const fusion::Fuser& fuser,
                                                           const fusion::CalibrationProcedure& c) {
  constexpr double kDeg = 180.0 / std::numbers::pi;
  const auto& bindings = fuser.config().imus;
  const auto& body = fuser.body_calibration().imus;
  const auto& solved = c.mounting_refinement();
  std::vector<CalibrationSegmentStatus> out;
  for (std::size_t i = 0; i < bindings.size(); ++i) {
    CalibrationSegmentStatus seg;
    seg.slot = bindings[i].device_id;
    seg.segment = std::string(skel::joint_name(bindings[i].segment));
    seg.calibrated = i < body.size() && body[i].calibrated;
    if (i < solved.size() && solved[i].refined) {
      seg.residual_deg = solved[i].fit.residual * kDeg;
    } else if (i < solved.size()) {
      seg.note = solved[i].why_not;
    } else {
      seg.note = "one static pose: no multi-pose mounting solve";
    }
    out.push_back(std::move(seg));
  }
  return out;
}

}  // namespace

std::string calibration_pose_name(const fusion::CalibrationStep& step) {
  using K = fusion::CalibrationStepKind;
  switch (step.kind) {
    case K::stand_still: return "stand_still";
    case K::mag_rotation: return "mag_rotation";
    case K::body_t_pose: return "t_pose";
    case K::body_n_pose: return "n_pose";
    case K::elbow_flexion: return "elbow_flexion";
    case K::hand_pose: return "hand_" + std::string(fusion::to_string(step.hand_pose));
  }
  return "";
}

CalibrationStatusView calibration_status(const Pipeline& pipeline, std::int64_t now_ns) {
  CalibrationStatusView v;
  const fusion::CalibrationProcedure* c = pipeline.calibration();
  if (c == nullptr) return v;
  v.state = std::string(to_string(c->status()));
  if (c->step() < c->plan().steps.size()) {
    const fusion::CalibrationStep& step = c->plan().steps[c->step()];
    v.step = step.instruction;
    v.step_number = static_cast<std::uint32_t>(c->step() + 1);
    v.steps = static_cast<std::uint32_t>(c->plan().steps.size());
    v.progress = c->step_progress(now_ns);
    v.pose = calibration_pose_name(step);
    v.step_remaining_s = step.duration_s * (1.0 - v.progress);
  }
  v.messages = c->messages();
  if (c->status() != fusion::CalibrationStatus::running) {
    v.segments = calibration_segments(pipeline.fuser(), *c);
  }
  return v;
}

}  // namespace demtrack::daemon
