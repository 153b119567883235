#include "fusion/calibration_procedure.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <utility>

#include "fusion/elbow_axis_calibration.hpp"
#include "fusion/heading_rereference.hpp"

namespace demtrack::fusion {
namespace {

constexpr double kNsPerS = 1e9;

std::int64_t to_ns(double s) { return static_cast<std::int64_t>(std::llround(s * kNsPerS)); }

std::string side_name(skel::Side s) { return s == skel::Side::left ? "left" : "right"; }

std::string step_label(const CalibrationStep& s) {
  switch (s.kind) {
    case CalibrationStepKind::body_n_pose: return "N-pose";
    case CalibrationStepKind::body_t_pose: return "T-pose";
    case CalibrationStepKind::hand_pose: return std::string(to_string(s.hand_pose));
    case CalibrationStepKind::elbow_flexion: return "elbow flexion";
    case CalibrationStepKind::mag_rotation: return "magnetometer rotations";
    case CalibrationStepKind::stand_still: return "stand still";
  }
  return "?";
}

CalibrationStep make_step(CalibrationStepKind kind, double duration_s, const char* instruction) {
  CalibrationStep s;
  s.kind = kind;
  s.duration_s = duration_s;
  s.instruction = instruction;
  return s;
}

// A step whose motion is the step (not a pose to hold): collected over
// nearly all of it; the first and last 5 % are the transitions from and
// back to the rest pose.
CalibrationStep motion_step(CalibrationStepKind kind, double duration_s, const char* instruction) {
  CalibrationStep s = make_step(kind, duration_s, instruction);
  s.settle_fraction = 0.05;
  s.end_fraction = 0.95;
  return s;
}

CalibrationStep hand_step(HandCalibrationPose pose, const char* instruction) {
  CalibrationStep s = make_step(CalibrationStepKind::hand_pose, 1.2, instruction);
  s.hand_pose = pose;
  return s;
}

}  // namespace

constexpr std::string_view kFunctionalSuffix = "+functional";

CalibrationPlan CalibrationPlan::standard(bool functional, bool two_pose) {
  CalibrationPlan p;
  p.name = std::string(two_pose ? "two-pose" : "standard") +
           (functional ? std::string(kFunctionalSuffix) : std::string());
  if (two_pose) {
    p.steps.push_back(make_step(
        CalibrationStepKind::body_t_pose, 4.0,
        "Stand upright facing forward with your arms stretched out sideways at shoulder height, "
        "palms down, and hold still."));
  }
  p.steps.push_back(make_step(
      CalibrationStepKind::body_n_pose, 4.0,
      "Stand upright facing forward with your arms hanging relaxed at your sides, palms towards "
      "your thighs, and hold still."));
  p.steps.push_back(hand_step(HandCalibrationPose::open,
                              "Open both hands flat with the fingers straight and together."));
  p.steps.push_back(
      hand_step(HandCalibrationPose::grip, "Close both hands loosely as if holding a bottle."));
  p.steps.push_back(
      hand_step(HandCalibrationPose::fist, "Make a tight fist with both hands, thumbs outside."));
  p.steps.push_back(hand_step(HandCalibrationPose::spread,
                              "Open both hands and spread the fingers as wide as you can."));
  if (functional) {
    // Two flex/extend cycles.
    p.steps.push_back(motion_step(
        CalibrationStepKind::elbow_flexion, 4.0,
        "Keeping your upper arms still at your sides, bend both elbows fully and straighten them "
        "again, twice, slowly."));
  }
  return p;
}

CalibrationPlan CalibrationPlan::full(bool functional) {
  CalibrationPlan p;
  p.steps.push_back(
      make_step(CalibrationStepKind::stand_still, 3.0,
                "Stand upright with your arms hanging relaxed at your sides and hold still."));
  p.steps.push_back(motion_step(
      CalibrationStepKind::mag_rotation, 10.0,
      "Slowly raise your arms, swing them forward and back, turn your forearms and hands over and "
      "twist your torso, as shown."));
  const CalibrationPlan rest = standard(functional, true);
  p.steps.insert(p.steps.end(), rest.steps.begin(), rest.steps.end());
  p.name = "full" + (functional ? std::string(kFunctionalSuffix) : std::string());
  return p;
}

const std::vector<std::string_view>& CalibrationPlan::base_names() {
  static const std::vector<std::string_view> names = {"standard", "two-pose", "full"};
  return names;
}

std::optional<CalibrationPlan> CalibrationPlan::named(std::string_view name) {
  const bool functional = name.ends_with(kFunctionalSuffix);
  if (functional) name.remove_suffix(kFunctionalSuffix.size());
  if (name == "standard") return standard(functional);
  if (name == "two-pose") return standard(functional, true);
  if (name == "full") return full(functional);
  return std::nullopt;
}

double CalibrationPlan::duration_s() const {
  double d = 0;
  for (const CalibrationStep& s : steps) d += s.duration_s;
  return d;
}

std::string_view to_string(CalibrationStatus s) {
  switch (s) {
    case CalibrationStatus::running: return "running";
    case CalibrationStatus::done: return "done";
    case CalibrationStatus::failed: return "failed";
  }
  return "unknown";
}

static bool glove_bound(const Fuser& f, skel::Side side) {
  for (const GloveBinding& g : f.config().gloves)
    if (g.side == side) return true;
  return false;
}

struct CalibrationProcedure::Impl {
  /// Running sum of one side's glove samples over a hand pose's window.
  struct GloveMean {
    std::optional<GloveSample> sum;  // present bits and ids from the first sample
    std::size_t count = 0;
    std::int64_t last_host_ns = 0;
    bool any = false;
  };
  std::vector<std::int64_t> step_start_ns;         // per step, plus the end of the plan
  std::array<GloveMean, 2> glove;                  // current hand step, per side
  std::array<bool, 2> glove_captured{};            // any pose captured, per side
  bool body_done = false;                          // current body step calibrated
  std::optional<anat::PostureAngles> static_pose;  // of the last body step that calibrated
  std::optional<ElbowAxisCalibration> elbow;       // current elbow step
  std::array<std::optional<ElbowRefinement>, 2> elbow_result;  // of the last elbow step
  std::vector<StaticPoseCapture> static_captures;              // every body step so far
  std::vector<MultiPoseImuResult> mounting;                    // of the last multi-pose solve
  std::vector<std::optional<MagSphere>> mag;                   // of the last mag step
  bool mag_collecting = false;                                 // current mag step
  bool failed = false;
};

CalibrationProcedure::CalibrationProcedure(CalibrationPlan plan, std::int64_t start_ns)
    : plan_(std::move(plan)), start_ns_(start_ns), impl_(std::make_shared<Impl>()) {
  // Step boundaries from the cumulative durations in s, rounded once, so
  // every consumer of the plan (sim prelude, replay) agrees to the ns.
  double t = 0;
  for (const CalibrationStep& s : plan_.steps) {
    impl_->step_start_ns.push_back(start_ns_ + to_ns(t));
    t += std::max(0.0, s.duration_s);
  }
  impl_->step_start_ns.push_back(start_ns_ + to_ns(t));
  if (plan_.steps.empty()) status_ = CalibrationStatus::done;
}

double CalibrationProcedure::step_progress(std::int64_t t_ns) const {
  if (step_ >= plan_.steps.size()) return 1.0;
  const std::int64_t a = impl_->step_start_ns[step_];
  const std::int64_t b = impl_->step_start_ns[step_ + 1];
  if (b <= a) return 1.0;
  return std::clamp(static_cast<double>(t_ns - a) / static_cast<double>(b - a), 0.0, 1.0);
}

std::optional<ElbowRefinement> CalibrationProcedure::elbow_refinement(skel::Side side) const {
  return impl_->elbow_result[static_cast<std::size_t>(side)];
}

const std::vector<MultiPoseImuResult>& CalibrationProcedure::mounting_refinement() const {
  return impl_->mounting;
}

const std::vector<std::optional<MagSphere>>& CalibrationProcedure::mag_calibration() const {
  return impl_->mag;
}

void CalibrationProcedure::finish_mag(Fuser& fuser, const CalibrationStep& step) {
  Impl& m = *impl_;
  m.mag_collecting = false;
  m.mag.assign(fuser.config().imus.size(), std::nullopt);
  for (std::size_t i = 0; i < fuser.config().imus.size(); ++i) {
    const ImuBinding& b = fuser.config().imus[i];
    if (!b.track.use_magnetometer || b.track.use_device_orientation) continue;
    std::string error;
    m.mag[i] = fuser.imu_track(i).finish_mag_calibration(MagSphereOptions{}, &error);
    // Not a failure: the IMU keeps its uncalibrated magnetometer (the
    // torso may not turn far enough, or a tool was near).
    if (!m.mag[i])
      notes_.push_back(step_label(step) + ": imu " + b.device_id + " hard iron not fitted (" +
                       error + ")");
  }
}

CalibrationStatus CalibrationProcedure::update(Fuser& fuser, std::int64_t t_ns) {
  Impl& m = *impl_;
  while (step_ < plan_.steps.size()) {
    const CalibrationStep& step = plan_.steps[step_];
    const std::int64_t a = m.step_start_ns[step_];
    const std::int64_t b = m.step_start_ns[step_ + 1];
    const auto span = static_cast<double>(b - a);
    const std::int64_t w0 =
        a + static_cast<std::int64_t>(std::llround(step.settle_fraction * span));
    const std::int64_t w1 = a + static_cast<std::int64_t>(std::llround(step.end_fraction * span));
    if (t_ns < a) break;

    switch (step.kind) {
      case CalibrationStepKind::body_n_pose:
      case CalibrationStepKind::body_t_pose:
        // Calibrate once, at the first tick at or after the window's end
        // (or at the step's last tick if the ticks skip the window end).
        if (!m.body_done && t_ns >= std::min(w1, b)) {
          const anat::PostureAngles posture =
              step.kind == CalibrationStepKind::body_n_pose ? anat::n_pose() : anat::t_pose();
          const std::int64_t at = std::min(t_ns, b);
          if (auto err = fuser.calibrate(posture, at)) {
            messages_.push_back(step_label(step) + ": " + *err);
            m.failed = true;
          }
          m.static_pose = posture;
          m.body_done = true;
          // Every static pose after the first: solve the mountings from
          // all of them (IMUs whose segment kept its inclination keep the
          // single-pose result just computed).
          m.static_captures.push_back(capture_static_pose(fuser, posture, at));
          if (m.static_captures.size() >= 2) {
            m.mounting = refine_mounting(fuser, m.static_captures);
            for (std::size_t i = 0; i < m.mounting.size(); ++i) {
              const MultiPoseImuResult& r = m.mounting[i];
              // Too little spread is expected (the torso stays upright);
              // a residual is worth telling, the single-pose result stays.
              if (!r.refined && r.fit.spread >= MultiPoseOptions{}.min_spread_rad)
                notes_.push_back(step_label(step) + ": imu " + fuser.config().imus[i].device_id +
                                 " mounting not refined (" + r.why_not + ")");
              if (r.heading_outlier)
                notes_.push_back(step_label(step) + ": imu " + fuser.config().imus[i].device_id +
                                 " heading " +
                                 std::to_string(std::lround(*r.heading_outlier * 180 / M_PI)) +
                                 "° off the other IMUs' (a magnetic disturbance at a pose?), "
                                 "their median used");
            }
          }
        }
        break;
      case CalibrationStepKind::hand_pose:
        if (t_ns >= w0 && t_ns <= w1) {
          for (const skel::Side side : {skel::Side::left, skel::Side::right}) {
            const auto latest = fuser.latest_glove(side);
            if (!latest || latest->host_ns < w0 || latest->host_ns > w1) continue;
            Impl::GloveMean& g = m.glove[static_cast<std::size_t>(side)];
            if (g.any && latest->host_ns == g.last_host_ns) continue;  // seen already
            if (!g.sum) {
              g.sum = *latest;
            } else {
              for (std::size_t i = 0; i < kGloveSensorCount; ++i)
                g.sum->normalized[i] += latest->normalized[i];
              g.sum->present &= latest->present;
            }
            ++g.count;
            g.last_host_ns = latest->host_ns;
            g.any = true;
          }
        }
        break;
      case CalibrationStepKind::mag_rotation:
        // Collect raw readings from the window's start to its end.
        if (!m.mag_collecting && t_ns >= w0 && t_ns <= w1) {
          for (std::size_t i = 0; i < fuser.config().imus.size(); ++i)
            if (fuser.config().imus[i].track.use_magnetometer &&
                !fuser.config().imus[i].track.use_device_orientation)
              fuser.imu_track(i).start_mag_calibration();
          m.mag_collecting = true;
        }
        if (m.mag_collecting && t_ns >= w1) finish_mag(fuser, step);
        break;
      case CalibrationStepKind::stand_still: break;  // the filters do the work
      case CalibrationStepKind::elbow_flexion:
        if (!m.elbow) m.elbow.emplace(fuser);
        if (t_ns >= w0 && t_ns <= w1) m.elbow->sample(fuser, t_ns);
        break;
    }

    if (t_ns < b) break;  // the step goes on

    // The step ends: apply what it measured.
    if (step.kind == CalibrationStepKind::hand_pose) {
      for (const skel::Side side : {skel::Side::left, skel::Side::right}) {
        const auto k = static_cast<std::size_t>(side);
        Impl::GloveMean& g = m.glove[k];
        if (!glove_bound(fuser, side)) continue;  // the station has no glove on this side
        if (g.count == 0) {
          messages_.push_back("glove " + side_name(side) + ": no samples during '" +
                              step_label(step) + "'");
          continue;
        }
        GloveSample mean = *g.sum;
        for (double& v : mean.normalized) v /= static_cast<double>(g.count);
        fuser.glove_calibration(side).capture(step.hand_pose, mean);
        m.glove_captured[k] = true;
      }
      m.glove = {};
      // After the last hand pose of the plan: fit both sides.
      bool more_hand_steps = false;
      for (std::size_t i = step_ + 1; i < plan_.steps.size(); ++i)
        more_hand_steps |= plan_.steps[i].kind == CalibrationStepKind::hand_pose;
      if (!more_hand_steps) {
        for (const skel::Side side : {skel::Side::left, skel::Side::right}) {
          if (!glove_bound(fuser, side)) continue;
          if (!m.glove_captured[static_cast<std::size_t>(side)]) {
            messages_.push_back("glove " + side_name(side) + ": no samples, not calibrated");
            m.failed = true;
            continue;
          }
          if (auto err = fuser.glove_calibration(side).fit()) {
            messages_.push_back("glove " + side_name(side) + ": " + *err);
            m.failed = true;
          }
        }
      }
    }
    if (step.kind == CalibrationStepKind::mag_rotation && m.mag_collecting) finish_mag(fuser, step);
    if (step.kind == CalibrationStepKind::stand_still) {
      for (std::size_t i = 0; i < fuser.config().imus.size(); ++i) {
        const ImuBinding& imu = fuser.config().imus[i];
        if (imu.track.use_device_orientation || fuser.imu_track(i).filter().at_rest()) continue;
        notes_.push_back(step_label(step) + ": imu " + imu.device_id +
                         " was not at rest, its gyro bias is estimated in motion only");
      }
    }
    if (step.kind == CalibrationStepKind::elbow_flexion) {
      if (!m.static_pose) {
        messages_.push_back("elbow flexion: no static pose calibrated before it");
        m.failed = true;
      } else if (m.elbow) {
        for (std::string& msg : m.elbow->apply(fuser, *m.static_pose)) {
          messages_.push_back(std::move(msg));
          m.failed = true;
        }
        for (const skel::Side side : {skel::Side::left, skel::Side::right})
          m.elbow_result[static_cast<std::size_t>(side)] = m.elbow->result(side);
      }
      m.elbow.reset();
    }
    m.body_done = false;
    ++step_;
  }
  if (step_ >= plan_.steps.size() && status_ == CalibrationStatus::running) {
    // The poses' headings with what the filters learnt since (the
    // averaging the hard-iron fit restarted, a transient field at a pose).
    rereference_headings(fuser, m.static_captures, m.mounting);
    status_ = m.failed ? CalibrationStatus::failed : CalibrationStatus::done;
  }
  return status_;
}

}  // namespace demtrack::fusion
