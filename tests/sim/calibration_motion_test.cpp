// The calibration prelude (what a simulated trainee performs for a plan)
// and, driven by it through the simulator's IMU models, the procedure's
// functional elbow calibration: a forearm IMU mounted rotated about the
// forearm, in 6D mode (no magnetometer), is calibrated wrongly by the
// N-pose alone; the elbow flexion step recovers the flexion axis and the
// forearm's tracking error drops.
#include "sim/motion/calibration_motion.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "fusion/calibration_procedure.hpp"
#include "fusion/elbow_axis_calibration.hpp"
#include "fusion/fuser.hpp"
#include "sim/devices/imu_model.hpp"

namespace demtrack::sim {
namespace {

using fusion::CalibrationPlan;
using fusion::CalibrationStepKind;
using skel::BodyJoint;
using skel::joint;
using skel::Side;

constexpr double kDeg = 3.14159265358979323846 / 180.0;
constexpr double kPreroll = 8.0;  // s standing still before the plan

std::int64_t ns(double t) { return static_cast<std::int64_t>(std::llround(t * 1e9)); }

void expect_arm_eq(const anat::ArmAngles& a, const anat::ArmAngles& b, const std::string& where) {
  EXPECT_NEAR(a.clavicle_elevation, b.clavicle_elevation, 1e-12) << where;
  EXPECT_NEAR(a.elevation, b.elevation, 1e-12) << where;
  EXPECT_NEAR(a.azimuth, b.azimuth, 1e-12) << where;
  EXPECT_NEAR(a.humeral_twist, b.humeral_twist, 1e-12) << where;
  EXPECT_NEAR(a.elbow_flexion, b.elbow_flexion, 1e-12) << where;
  EXPECT_NEAR(a.forearm_twist, b.forearm_twist, 1e-12) << where;
  EXPECT_NEAR(a.wrist_flexion, b.wrist_flexion, 1e-12) << where;
}

void expect_hand_eq(const anat::HandAngles& a, const anat::HandAngles& b,
                    const std::string& where) {
  EXPECT_NEAR(a.thumb.cmc_flexion, b.thumb.cmc_flexion, 1e-12) << where;
  EXPECT_NEAR(a.thumb.cmc_abduction, b.thumb.cmc_abduction, 1e-12) << where;
  EXPECT_NEAR(a.thumb.mcp_flexion, b.thumb.mcp_flexion, 1e-12) << where;
  EXPECT_NEAR(a.thumb.ip_flexion, b.thumb.ip_flexion, 1e-12) << where;
  for (std::size_t f = 0; f < 4; ++f) {
    EXPECT_NEAR(a.fingers[f].mcp_flexion, b.fingers[f].mcp_flexion, 1e-12) << where;
    EXPECT_NEAR(a.fingers[f].pip_flexion, b.fingers[f].pip_flexion, 1e-12) << where;
    EXPECT_NEAR(a.fingers[f].dip_flexion, b.fingers[f].dip_flexion, 1e-12) << where;
    EXPECT_NEAR(a.fingers[f].spread, b.fingers[f].spread, 1e-12) << where;
  }
}

TEST(CalibrationPrelude, EachStepHoldsItsPoseInItsWindow) {
  const CalibrationPlan plan = CalibrationPlan::standard(true);
  const auto prelude = calibration_prelude(plan);
  EXPECT_DOUBLE_EQ(prelude->duration(), plan.duration_s());
  const BodyAngles neutral = neutral_pose();
  const anat::PostureAngles n = anat::n_pose();
  double start = 0;
  for (const auto& step : plan.steps) {
    const double w0 = start + step.settle_fraction * step.duration_s;
    const double w1 = start + step.end_fraction * step.duration_s;
    const double mid = 0.5 * (w0 + w1);
    const std::string where = "step at " + std::to_string(start) + " s";
    for (const double t : {w0, mid, w1}) {
      const BodyAngles a = prelude->angles(t);
      for (std::size_t s = 0; s < 2; ++s) {
        if (step.kind == CalibrationStepKind::elbow_flexion) continue;
        expect_arm_eq(a.arms[s], n.arms[s], where);
        if (step.kind == CalibrationStepKind::hand_pose)
          expect_hand_eq(a.hands[s], fusion::reference_hand(step.hand_pose), where);
        else
          expect_hand_eq(a.hands[s], neutral.hands[s], where);
      }
    }
    if (step.kind == CalibrationStepKind::elbow_flexion) {
      // Extended at the window's ends and middle, flexed to the peak at a
      // quarter and three quarters; the upper arms never move.
      const double q = (w1 - w0) / 4;
      for (int k = 0; k <= 4; ++k) {
        const BodyAngles a = prelude->angles(w0 + k * q);
        for (std::size_t s = 0; s < 2; ++s) {
          EXPECT_NEAR(a.arms[s].elbow_flexion,
                      k % 2 == 1 ? kCalibrationElbowPeak : n.arms[s].elbow_flexion, 1e-9)
              << k;
        }
      }
      for (double t = start; t <= start + step.duration_s; t += 0.01) {
        const BodyAngles a = prelude->angles(t);
        for (std::size_t s = 0; s < 2; ++s) {
          anat::ArmAngles still = a.arms[s];
          still.elbow_flexion = n.arms[s].elbow_flexion;
          expect_arm_eq(still, n.arms[s], where + " t=" + std::to_string(t));
          EXPECT_GE(a.arms[s].elbow_flexion, n.arms[s].elbow_flexion - 1e-12);
          EXPECT_LE(a.arms[s].elbow_flexion, kCalibrationElbowPeak + 1e-12);
        }
        if (HasFailure()) return;
      }
    }
    start += step.duration_s;
  }
  // It ends in the neutral pose.
  const BodyAngles end = prelude->angles(plan.duration_s());
  for (std::size_t s = 0; s < 2; ++s) {
    expect_arm_eq(end.arms[s], neutral.arms[s], "end");
    expect_hand_eq(end.hands[s], neutral.hands[s], "end");
  }
}

TEST(CalibrationPrelude, TPoseStepHoldsArmsOutSideways) {
  CalibrationPlan plan = CalibrationPlan::standard();
  plan.steps[0].kind = CalibrationStepKind::body_t_pose;
  const auto prelude = calibration_prelude(plan);
  const BodyAngles a = prelude->angles(2.0);
  for (std::size_t s = 0; s < 2; ++s) expect_arm_eq(a.arms[s], anat::ArmAngles{}, "t-pose");
  // Hand poses keep the arms where the body step put them.
  const BodyAngles b = prelude->angles(4.6);
  for (std::size_t s = 0; s < 2; ++s) {
    expect_arm_eq(b.arms[s], anat::ArmAngles{}, "open");
    expect_hand_eq(b.hands[s], fusion::reference_hand(fusion::HandCalibrationPose::open), "open");
  }
  // The transition into the T-pose happens before the window.
  EXPECT_LT(prelude->angles(0.0).arms[0].elevation, -1.0);
}

TEST(CalibrationPrelude, EmptyPlan) {
  const auto prelude = calibration_prelude(CalibrationPlan{});
  EXPECT_EQ(prelude->duration(), 0.0);
  expect_arm_eq(prelude->angles(0).arms[1], neutral_pose().arms[1], "empty");
}

// ---------------------------------------------------------------------------
// Functional elbow calibration through the simulator.

struct ElbowRig {
  skel::Skeleton skeleton = skel::Skeleton::from_measurements({});
  std::vector<ImuModel> imus;
  fusion::FuserConfig config;
  std::array<Eigen::Quaterniond, 2> forearm_sensor_to_segment;
};

// Upper arms 9D, mounted as nominal; forearms 6D, mounted rotated by
// `error` (rad) about the forearm bone — invisible to the N-pose, which
// takes it for a heading offset.
ElbowRig elbow_rig(double error, std::uint64_t seed) {
  ElbowRig r;
  Rng rng(seed);
  for (const Side side : {Side::left, Side::right}) {
    const bool left = side == Side::left;
    for (const bool fore : {false, true}) {
      const skel::JointIndex seg =
          joint(left ? (fore ? BodyJoint::left_forearm : BodyJoint::left_upper_arm)
                     : (fore ? BodyJoint::right_forearm : BodyJoint::right_upper_arm));
      const auto& info = r.skeleton.info(seg);
      ImuMount m;
      m.segment = seg;
      if (fore) {
        m.sensor_to_segment = Eigen::Quaterniond(Eigen::AngleAxisd(error, info.bone_axis));
        r.forearm_sensor_to_segment[static_cast<std::size_t>(side)] = m.sensor_to_segment;
      }
      m.offset = info.bone_axis * (0.5 * info.bone_length) + Eigen::Vector3d(0, 0, 0.03);
      r.imus.emplace_back(m, ImuErrors{}, rng.next());
      fusion::ImuBinding b;
      b.device_id = std::string(left ? "l-" : "r-") + (fore ? "fore" : "upper");
      b.segment = seg;
      b.track.use_magnetometer = !fore;
      r.config.imus.push_back(b);
    }
  }
  return r;
}

struct ElbowRun {
  std::array<std::optional<fusion::ElbowRefinement>, 2> refinement;
  std::array<double, 2> rms_with = {0, 0}, rms_without = {0, 0};  // forearm local error, rad
  std::vector<std::string> messages;
  fusion::CalibrationStatus status = fusion::CalibrationStatus::running;
};

// The functional plan's prelude, then 6 s of reaching with elbow flexion
// and forearm twist. Two fusers see the same samples: one runs the
// functional plan, the other the plan without the elbow step.
ElbowRun run_elbow(double error, std::uint64_t seed) {
  ElbowRig rig = elbow_rig(error, seed);
  const CalibrationPlan with = CalibrationPlan::standard(true);
  const CalibrationPlan without = CalibrationPlan::standard(false);
  // The trainee stands still before the plan starts, so the orientation
  // filters have settled when the N-pose is captured.
  auto motion = std::make_unique<Session>();
  motion->add(std::make_unique<KeyframeMotion>(
                  "stand", std::vector<KeyframeMotion::Key>{{0.0, neutral_pose()},
                                                            {kPreroll, neutral_pose()}}),
              0.0);
  motion->add(calibration_prelude(with), 0.0);
  const double eval_start = kPreroll + with.duration_s() + 1.0;
  BodyAngles reach = neutral_pose();
  std::vector<KeyframeMotion::Key> keys{{0.0, neutral_pose()}};
  for (std::size_t s = 0; s < 2; ++s) {
    reach.arms[s].azimuth = 1.1;
    reach.arms[s].elevation = -0.4;
    reach.arms[s].elbow_flexion = 1.2;
    reach.arms[s].forearm_twist = 0.5;
  }
  keys.push_back({1.5, reach});
  BodyAngles back = reach;
  for (auto& arm : back.arms) {
    arm.elbow_flexion = 0.3;
    arm.forearm_twist = -0.3;
    arm.azimuth = 0.4;
  }
  keys.push_back({3.0, back});
  keys.push_back({4.5, reach});
  keys.push_back({6.0, neutral_pose()});
  motion->add(std::make_unique<KeyframeMotion>("reach", keys), 0.0);

  fusion::Fuser a(rig.config), b(rig.config);
  fusion::CalibrationProcedure pa(with, ns(kPreroll)), pb(without, ns(kPreroll));
  ElbowRun out;
  std::array<int, 2> n{};
  int tick = 0;
  for (double t = 0.01; t < motion->duration(); t += 0.01) {
    for (std::size_t i = 0; i < rig.imus.size(); ++i) {
      for (const ImuReading& r : rig.imus[i].advance(*motion, rig.skeleton, t)) {
        ImuSample s;
        s.device_id = rig.config.imus[i].device_id;
        s.host_ns = ns(r.t);
        s.gyro = r.gyro;
        s.accel = r.accel;
        s.mag = r.mag;
        a.push(s);
        b.push(s);
      }
    }
    pa.update(a, ns(t));
    pb.update(b, ns(t));
    // Frames only where scored (the procedure needs none), at 20 Hz.
    if (t < eval_start || ++tick % 5 != 0) continue;
    const fusion::Frame& fa = a.frame_at(ns(t));
    const fusion::Frame& fb = b.frame_at(ns(t));
    const BodyPose truth = motion->pose(rig.skeleton, t);
    for (const Side side : {Side::left, Side::right}) {
      const auto k = static_cast<std::size_t>(side);
      const skel::JointIndex j =
          joint(side == Side::left ? BodyJoint::left_forearm : BodyJoint::right_forearm);
      const double ea = fa.joints[j].local.real.angularDistance(truth.local[j]);
      const double eb = fb.joints[j].local.real.angularDistance(truth.local[j]);
      out.rms_with[k] += ea * ea;
      out.rms_without[k] += eb * eb;
      ++n[k];
    }
  }
  for (std::size_t k = 0; k < 2; ++k) {
    out.rms_with[k] = std::sqrt(out.rms_with[k] / n[k]);
    out.rms_without[k] = std::sqrt(out.rms_without[k] / n[k]);
  }
  for (const Side side : {Side::left, Side::right})
    out.refinement[static_cast<std::size_t>(side)] = pa.elbow_refinement(side);
  out.messages = pa.messages();
  out.status = pa.status();
  (void)rig;
  return out;
}

TEST(ElbowAxisCalibrationSim, RecoversAMountingErrorAboutTheForearm) {
  constexpr double kError = 30 * kDeg;
  const ElbowRig rig = elbow_rig(kError, 11);
  const ElbowRun r = run_elbow(kError, 11);
  EXPECT_EQ(r.status, fusion::CalibrationStatus::done);
  for (const std::string& m : r.messages) ADD_FAILURE() << m;
  for (const Side side : {Side::left, Side::right}) {
    const auto k = static_cast<std::size_t>(side);
    ASSERT_TRUE(r.refinement[k].has_value()) << k;
    const fusion::ElbowRefinement& e = *r.refinement[k];
    // The true flexion axis in the sensor frame: segment → sensor is the
    // inverse of the mount's sensor → segment.
    const Eigen::Vector3d truth = rig.forearm_sensor_to_segment[k].conjugate() *
                                  fusion::elbow_flexion_axis(rig.skeleton, side);
    const double axis_error = std::acos(std::clamp(e.measured.axis.dot(truth), -1.0, 1.0));
    std::printf(
        "  %s: axis error %.3f deg (dominance %.4f, rms %.2f rad/s, %zu samples), "
        "correction %.2f deg, misfit %.2f -> %.2f deg; forearm RMSE %.2f deg without, "
        "%.2f deg with the elbow step\n",
        side == Side::left ? "left" : "right", axis_error / kDeg, e.measured.dominance,
        e.measured.rms_rate, e.measured.samples, e.correction / kDeg, e.misfit_before / kDeg,
        e.misfit_after / kDeg, r.rms_without[k] / kDeg, r.rms_with[k] / kDeg);
    EXPECT_LT(axis_error, 1.0 * kDeg);
    EXPECT_GT(e.misfit_before, 10 * kDeg);  // the N-pose alone got it wrong
    EXPECT_LT(e.misfit_after, 1.0 * kDeg);
    EXPECT_LT(r.rms_with[k], 0.5 * r.rms_without[k]);
  }
}

}  // namespace
}  // namespace demtrack::sim
