// The fuser against the simulator's ground truth: six IMUs (upper arm,
// forearm and hand on each side), a chest IMU (the torso's optional
// tracker) and two 14-sensor gloves with the sensor
// models' default errors, a static N-pose calibration and the glove
// calibration poses, then a randomised maintenance session. Joint-angle
// RMSE must stay within 1° for shoulder, elbow and wrist and 3° for the
// finger joints a 14-sensor glove measures.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <vector>

#include "fusion/accuracy.hpp"
#include "fusion/calibration_procedure.hpp"
#include "fusion/fuser.hpp"
#include "fusion/mounting_calibration.hpp"
#include "sim/devices/glove_model.hpp"
#include "sim/devices/imu_model.hpp"
#include "sim/motion/calibration_motion.hpp"
#include "sim/motion/ground_truth.hpp"
#include "sim/motion/motion_library.hpp"

namespace demtrack::sim {
namespace {

using skel::BodyJoint;
using skel::HandJoint;
using skel::joint;
using skel::Side;

constexpr double kBack = 0.8;          // s of neutral pose between the plan and the session
constexpr double kSessionBlend = 0.5;  // s, cross-fade from the N-pose into the session
constexpr double kRad = 180.0 / 3.14159265358979323846;
// Velocity bounds over the session (seeds 2024/77, full plan), set from
// the measured worst joint with a little room: angular velocity RMSE
// 7.90 °/s (right upper arm, true RMS 86 °/s), wrist linear 0.131 m/s.
constexpr double kRateBoundDegS = 10.0;
constexpr double kWristSpeedBoundMS = 0.15;

std::int64_t ns(double t) { return static_cast<std::int64_t>(std::llround(t * 1e9)); }

// The calibration plans the rig compares: the N-pose alone (the old
// standard), T-pose + N-pose, and the full plan (magnetometer rotations
// first).
enum class Plan { n_pose, two_pose, full };

fusion::CalibrationPlan plan_of(Plan p) {
  switch (p) {
    case Plan::n_pose: return fusion::CalibrationPlan::standard();
    case Plan::two_pose: return fusion::CalibrationPlan::standard(false, true);
    case Plan::full: return fusion::CalibrationPlan::full();
  }
  return {};
}

double session_start(Plan p) { return plan_of(p).duration_s() + kBack; }

// The plan's motions (as the simulated trainee performs them), a moment
// of neutral pose, then a session.
std::unique_ptr<Session> scenario(Plan plan, std::uint64_t seed, double session_s) {
  auto s = std::make_unique<Session>();
  s->add(calibration_prelude(plan_of(plan)), 0);
  const BodyAngles n = neutral_pose();
  s->add(std::make_unique<KeyframeMotion>("back",
                                          std::vector<KeyframeMotion::Key>{{0.0, n}, {kBack, n}}),
         0);
  // Cross-faded, not cut: the session's first motion starts mid-sway, so a
  // hard cut would be a pose jump, which the IMU model differentiates into
  // one sample of ~100–300 g (a teleport no trainee performs).
  s->add(make_session(seed, session_s), kSessionBlend);
  return s;
}

struct Rig {
  skel::Skeleton skeleton = skel::Skeleton::from_measurements({});
  std::vector<ImuModel> imus;
  std::vector<std::string> imu_ids;
  std::vector<GloveModel> gloves;
  fusion::FuserConfig config;
};

Rig make_rig(std::uint64_t seed, bool with_torso) {
  Rig r;
  Rng rng(seed);
  const std::pair<const char*, skel::JointIndex> placements[] = {
      {"imu-l-upper", joint(BodyJoint::left_upper_arm)},
      {"imu-l-fore", joint(BodyJoint::left_forearm)},
      {"imu-l-hand", joint(Side::left, HandJoint::wrist)},
      {"imu-r-upper", joint(BodyJoint::right_upper_arm)},
      {"imu-r-fore", joint(BodyJoint::right_forearm)},
      {"imu-r-hand", joint(Side::right, HandJoint::wrist)}};
  for (const auto& [id, segment] : placements) {
    ImuMount m;
    m.segment = segment;
    // Strapped on roughly as the profile says (identity), off by up to ~15°.
    const Eigen::Vector3d axis(rng.normal(), rng.normal(), rng.normal());
    m.sensor_to_segment =
        Eigen::Quaterniond(Eigen::AngleAxisd(rng.uniform(0.0, 0.25), axis.normalized()));
    const auto& info = r.skeleton.info(segment);
    m.offset = info.bone_axis * (0.5 * info.bone_length) + Eigen::Vector3d(0, 0, 0.03);
    r.imus.emplace_back(m, ImuErrors{}, rng.next());
    r.imu_ids.emplace_back(id);
    fusion::ImuBinding b;
    b.device_id = id;
    b.segment = segment;
    r.config.imus.push_back(b);
  }
  for (int side = 0; side < 2; ++side) {
    r.gloves.emplace_back(glove_5dt_14_sensors(), GloveErrors{}, rng.next());
    r.config.gloves.push_back({side == 0 ? "glove-l" : "glove-r", static_cast<Side>(side)});
  }
  if (with_torso) {
    // The torso IMU on the sternum. Drawn last, so the arm IMUs and the
    // gloves keep the errors they have without it.
    ImuMount m;
    m.segment = joint(BodyJoint::chest);
    const Eigen::Vector3d axis(rng.normal(), rng.normal(), rng.normal());
    m.sensor_to_segment =
        Eigen::Quaterniond(Eigen::AngleAxisd(rng.uniform(0.0, 0.25), axis.normalized()));
    m.offset = Eigen::Vector3d(0, 0.1, 0);  // in front of the chest
    r.imus.emplace_back(m, ImuErrors{}, rng.next());
    r.imu_ids.emplace_back("imu-chest");
    fusion::ImuBinding b;
    b.device_id = "imu-chest";
    b.segment = m.segment;
    r.config.imus.push_back(b);
  }
  return r;
}

struct Errors {
  std::map<std::string, std::pair<double, int>> sum;  // joint name → (Σ err², n)
  void add(const std::string& name, double err) {
    auto& [s, n] = sum[name];
    s += err * err;
    ++n;
  }
  double rmse(const std::string& name) const {
    const auto& [s, n] = sum.at(name);
    return std::sqrt(s / n);
  }
  double rmse_deg(const std::string& name) const {
    const auto& [s, n] = sum.at(name);
    return std::sqrt(s / n) * kRad;
  }
};

struct Result {
  Errors arm, finger;
  Errors arm_rate;      // angular velocity error, rad/s (rmse_deg gives deg/s)
  Errors wrist_lin;     // wrist linear velocity error, m/s (use rmse())
  bool failed = false;  // a fatal assertion inside run()
  std::map<std::string, std::pair<double, int>> arm_rate_truth;  // Σ|ω_true|², n
  // Per IMU (rig order), for diagnosing where arm errors come from: the
  // calibrated mounting against the true one (rad), and the filter's
  // sensor orientation against the true one over the scored session,
  // split into heading (about the vertical) and inclination (rad).
  std::vector<double> mount_error, mount_heading;
  std::vector<Errors> sensor;       // "heading", "tilt"
  std::vector<double> heading_sum;  // Σ signed heading error, rad (mean = sum / n)
  std::vector<fusion::MultiPoseImuResult> mounting;   // the two-pose solve, per IMU
  std::vector<std::optional<fusion::MagSphere>> mag;  // the hard-iron fits, per IMU
  std::string messages;                               // the procedure's
  std::vector<Eigen::Vector3d> mag_truth_sum;         // Σ (reading − true field), µT
  std::vector<int> mag_truth_n;
};

double rms(const std::pair<double, int>& v) { return std::sqrt(v.first / v.second); }

// Runs the scenario (calibrations, then the session) through the fuser
// and scores every tracked frame after the calibration phase.
constexpr std::uint64_t kRigSeed = 2024;
constexpr std::uint64_t kMotionSeed = 77;

void run(Result* out, bool with_torso, Plan plan, std::uint64_t rig_seed = kRigSeed,
         std::uint64_t motion_seed = kMotionSeed, bool joint_heading = true) {
  Rig rig = make_rig(rig_seed, with_torso);
  rig.config.joint_heading_constraints = joint_heading;
  auto motion = scenario(plan, motion_seed, 30.0);
  fusion::Fuser fuser(rig.config);
  fusion::CalibrationProcedure procedure(plan_of(plan), 0);
  const double end = motion->duration();
  const double dt_frame = 0.01;
  const double start = session_start(plan);
  Errors& arm = out->arm;
  Errors& finger = out->finger;
  bool recorded = false;

  const double glove_period = 1.0 / GloveErrors{}.rate_hz;
  double next_glove = 0;
  for (long k = 1; static_cast<double>(k) * dt_frame < end; ++k) {
    const double t = static_cast<double>(k) * dt_frame;
    // Devices deliver what they measured up to t.
    for (std::size_t i = 0; i < rig.imus.size(); ++i) {
      for (const ImuReading& r : rig.imus[i].advance(*motion, rig.skeleton, t)) {
        ImuSample s;
        s.device_id = rig.imu_ids[i];
        s.host_ns = ns(r.t);
        s.gyro = r.gyro;
        s.accel = r.accel;
        s.mag = r.mag;
        fuser.push(s);
        // The readings' offset from the true field (hard iron, plus the
        // soft iron's share, which averages out over many orientations).
        if (out->mag_truth_n.size() != rig.imus.size()) {
          out->mag_truth_n.assign(rig.imus.size(), 0);
          out->mag_truth_sum.assign(rig.imus.size(), Eigen::Vector3d::Zero());
        }
        if (r.t < start) {
          out->mag_truth_sum[i] +=
              r.mag - r.true_orientation.conjugate() * rig.imus[i].errors().earth_field;
          ++out->mag_truth_n[i];
        }
      }
    }
    while (next_glove < t) {
      const BodyAngles a = motion->angles(next_glove);
      for (std::size_t side = 0; side < 2; ++side) {
        const auto read = rig.gloves[side].read(a.hands[side], a.arms[side]);
        if (!read) continue;
        GloveSample g;
        g.device_id = rig.config.gloves[side].device_id;
        g.host_ns = ns(next_glove);
        g.hand = static_cast<Hand>(side);
        for (std::size_t i = 0; i < kGloveSensorCount; ++i) {
          if (rig.gloves[side].sensors().test(i))
            g.set(static_cast<GloveSensor>(i), (*read)[i], (*read)[i]);
        }
        fuser.push(g);
      }
      next_glove += glove_period;
    }
    procedure.update(fuser, ns(t));
    if (!recorded && procedure.status() != fusion::CalibrationStatus::running) {
      recorded = true;
      for (const auto& m : procedure.messages()) out->messages += m + "; ";
      for (const auto& m : procedure.notes()) out->messages += "note: " + m + "; ";
      out->mounting = procedure.mounting_refinement();
      out->mag = procedure.mag_calibration();
      for (std::size_t i = 0; i < rig.imus.size(); ++i) {
        const auto& c = fuser.body_calibration().imus[i];
        const Eigen::Quaterniond truth_s2s = rig.imus[i].mount().sensor_to_segment.conjugate();
        out->mount_error.push_back(c.segment_to_sensor.angularDistance(truth_s2s));
        out->mount_heading.push_back(c.heading);
      }
      out->sensor.resize(rig.imus.size());
      out->heading_sum.assign(rig.imus.size(), 0.0);
    }
    const fusion::Frame& f = fuser.frame_at(ns(t));
    if (t < start) continue;
    ASSERT_TRUE(recorded) << "calibration still running at the session's start";
    const BodyPose truth = motion->pose(rig.skeleton, t);
    const TruthFrame kin = truth_at(*motion, rig.skeleton, t);
    for (std::size_t i = 0; i < rig.imus.size(); ++i) {
      const auto q = fuser.imu_track(i).at(ns(t));
      if (!q) continue;
      const Eigen::Quaterniond want =
          imu_truth(*motion, rig.skeleton, rig.imus[i].mount(), ImuErrors{}.earth_field, t)
              .orientation;
      const Eigen::Quaterniond e = q->state.orientation * want.conjugate();  // in ENU
      const double heading = 2 * std::atan2(e.z(), e.w());
      const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
      const double tilt = std::acos(std::clamp(
          (q->state.orientation.conjugate() * up).dot(want.conjugate() * up), -1.0, 1.0));
      out->sensor[i].add("heading", std::remainder(heading, 2 * 3.14159265358979323846));
      out->heading_sum[i] += std::remainder(heading, 2 * 3.14159265358979323846);
      out->sensor[i].add("tilt", tilt);
    }
    const fusion::ScoringFrame fused_scored = fusion::scoring_frame(f);
    const fusion::ScoringFrame true_scored = scoring_frame(kin);
    for (const auto j : fusion::scored_arm_joints()) {
      ASSERT_TRUE(f.joints[j].flags.orientation_tracked) << skel::joint_name(j) << " t=" << t;
      const std::string name(skel::joint_name(j));
      arm.add(name, fusion::rotation_error_angle(fused_scored, true_scored, j));
      // The rate that goes with the scored rotation (the upper arm's
      // relative to the chest).
      const Eigen::Vector3d w_true = fusion::scored_angular_velocity(true_scored, j);
      out->arm_rate.add(name, (fusion::scored_angular_velocity(fused_scored, j) - w_true).norm());
      auto& [s2, n2] = out->arm_rate_truth[name];
      s2 += w_true.squaredNorm();
      ++n2;
      if (skel::joint_name(j).ends_with("wrist")) {
        out->wrist_lin.add(name, (f.joints[j].velocity_world - kin.joints[j].velocity).norm());
      }
    }
    // Finger joints a 14-sensor glove measures: MCP, PIP, DIP of the four
    // fingers, MCP and IP of the thumb.
    for (const Side side : {Side::left, Side::right}) {
      for (const HandJoint h :
           {HandJoint::index_proximal, HandJoint::index_intermediate, HandJoint::index_distal,
            HandJoint::middle_proximal, HandJoint::middle_intermediate, HandJoint::middle_distal,
            HandJoint::ring_proximal, HandJoint::ring_intermediate, HandJoint::ring_distal,
            HandJoint::little_proximal, HandJoint::little_intermediate, HandJoint::little_distal,
            HandJoint::thumb_proximal, HandJoint::thumb_distal}) {
        const auto j = joint(side, h);
        ASSERT_TRUE(f.joints[j].flags.orientation_tracked) << skel::joint_name(j) << " t=" << t;
        finger.add(std::string(skel::joint_name(j)),
                   f.joints[j].local.real.angularDistance(truth.local[j]));
      }
    }
  }
}

// The scenario is simulated once per plan for all tests of this suite
// (~60 s of motion through seven IMUs and two gloves). The full plan is
// the one asserted; the others are printed for comparison.
Result simulate(Plan plan) {
  Result x;
  run(&x, true, plan);
  x.failed = ::testing::Test::HasFatalFailure();
  return x;
}
const Result& result(Plan plan = Plan::full) {
  static const std::array<Result, 3> r = {simulate(Plan::n_pose), simulate(Plan::two_pose),
                                          simulate(Plan::full)};
  return r[static_cast<std::size_t>(plan)];
}

TEST(FusionAccuracy, ScenarioHasNoPoseJumps) {
  // Regression for the "inclination divergence after the rest": the hard cut
  // into the session made every arm IMU read one sample of 37–340 g at
  // t = 9.6 s, which tilted the filters by up to 38° for seconds. A pose jump
  // is not human motion; the sensors' true specific force must stay within a
  // consumer IMU's 16 g full scale everywhere.
  const Rig rig = make_rig(kRigSeed, true);
  const auto motion = scenario(Plan::full, kMotionSeed, 30.0);
  const double period = 1.0 / ImuErrors{}.rate_hz;
  for (std::size_t i = 0; i < rig.imus.size(); ++i) {
    double worst = 0, worst_t = 0;
    for (long k = 1; static_cast<double>(k) * period < motion->duration(); ++k) {
      const double t = static_cast<double>(k) * period;
      const ImuTruth tr =
          imu_truth(*motion, rig.skeleton, rig.imus[i].mount(), ImuErrors{}.earth_field, t);
      if (tr.specific_force.norm() > worst) {
        worst = tr.specific_force.norm();
        worst_t = t;
      }
    }
    EXPECT_LT(worst, 16 * kGravity) << rig.imu_ids[i] << " at t=" << worst_t;
  }
}

TEST(FusionAccuracy, FingerJointsWithinThreeDegrees) {
  const Result& r = result();
  ASSERT_FALSE(r.failed);
  double worst = 0;
  for (const auto& [name, v] : r.finger.sum) {
    std::printf("  %-24s RMSE %.3f deg\n", name.c_str(), r.finger.rmse_deg(name));
    EXPECT_LE(r.finger.rmse_deg(name), 3.0) << name;
    worst = std::max(worst, r.finger.rmse_deg(name));
  }
  EXPECT_EQ(r.finger.sum.size(), 2u * 14u);
  std::printf("  worst finger joint RMSE %.3f deg\n", worst);
}

// The target. Causes removed on the way: the untracked torso (the rig has
// a chest IMU; the session flexes and twists the spine by up to ~9°), the
// clavicle shrug no sensor sees (the shoulder is scored as the shoulder
// complex), a magnetic disturbance during the first-heading averaging, the
// mounting yaw a single static pose cannot see (the full plan's T-pose +
// N-pose solve), the gyro bias the first motion step met unestimated (the
// full plan starts by standing still), a transient field at one pose (a
// heading far off the other IMUs' is replaced by their median), most of
// the hard iron (the full plan's sphere/ellipsoid fit), the soft iron's
// rotation part (aligned to gravity), most transient fields that change
// neither the field's norm nor its dip (the heading innovation gate), and
// the forearm's and the hand's heading relative to the segment above (the
// elbows' and wrists' two axes, TwoAxisHeading). Measured, seeds 2024/77:
// left upper arm 0.62°, left forearm 0.59°, left wrist 0.68°, right upper
// arm 0.64°, right forearm 0.78°, right wrist 0.67° (the headings
// re-referenced at the plan's end, heading_rereference.hpp; before that
// the right upper arm was 0.88°; the hard-iron fit's start from blocks of
// time, orientation_mag_world_trim.hpp, took the left wrist from 0.59° to
// 0.68° on this rig and the arms' mean over 160 others from 0.62° to
// 0.57°). What remains is mostly heading: the upper arm's against the
// chest's, which a ball joint does not constrain (PerImuDiagnostics).
TEST(FusionAccuracy, ArmJointsWithinOneDegree) {
  const Result& r = result();
  ASSERT_FALSE(r.failed);
  ASSERT_EQ(r.arm.sum.size(), 6u);
  for (const auto& [name, v] : r.arm.sum) {
    std::printf("  %-24s RMSE %.3f deg\n", name.c_str(), r.arm.rmse_deg(name));
    EXPECT_LE(r.arm.rmse_deg(name), 1.0) << name;
  }
}

// The measured figures (above) with a little room, so a regression within
// the 1° shows.
TEST(FusionAccuracy, ArmJointsWithinTheMeasuredBound) {
  const Result& r = result();
  ASSERT_FALSE(r.failed);
  const std::map<std::string, double> bound = {{"left_upper_arm", 0.65}, {"left_forearm", 0.85},
                                               {"left_wrist", 0.75},     {"right_upper_arm", 0.7},
                                               {"right_forearm", 0.95},  {"right_wrist", 0.8}};
  ASSERT_EQ(r.arm.sum.size(), bound.size());
  for (const auto& [name, b] : bound) EXPECT_LE(r.arm.rmse_deg(name), b) << name;
}

// The elbows' and wrists' two axes hold the forearm's and the hand's
// heading to the segment above. How much that gives depends on how far
// the forearm IMU's heading is off its upper arm's after the calibration:
// measured over three rigs (2024, 101, 202; motion seed 77), forearm RMSE
// with and without the correction: 0.61/0.74 against 0.57/0.86, 0.50/0.77
// against 0.72/1.09, 0.64/0.56 against 0.64/0.63 (left/right, deg), a
// mean of 0.64 against 0.75. (Before the magnetometer calibration's
// world-frame trim the headings were further apart after calibration and
// the correction gained more: 0.73 against 0.94. Since the correction
// allows for a real elbow's violation, TwoAxisHeadingParams::noise_deg,
// it gains a little less on these exact hinges.)
TEST(FusionAccuracy, TwoAxisJointsCorrectTheForearmsHeading) {
  double on_sum = 0, off_sum = 0;
  for (const std::uint64_t rig : {kRigSeed, std::uint64_t{101}, std::uint64_t{202}}) {
    Result on, off;
    run(&on, true, Plan::full, rig, kMotionSeed, true);
    run(&off, true, Plan::full, rig, kMotionSeed, false);
    ASSERT_FALSE(::testing::Test::HasFatalFailure());
    ASSERT_FALSE(on.failed || off.failed);
    for (const char* name : {"left_forearm", "right_forearm"}) {
      std::printf("  rig %-5llu %-16s RMSE %.3f deg, without the two-axis correction %.3f deg\n",
                  static_cast<unsigned long long>(rig), name, on.arm.rmse_deg(name),
                  off.arm.rmse_deg(name));
      // Where the headings agree already it may cost a little, never much.
      EXPECT_LT(on.arm.rmse_deg(name), off.arm.rmse_deg(name) + 0.15) << rig << " " << name;
      on_sum += on.arm.rmse_deg(name);
      off_sum += off.arm.rmse_deg(name);
    }
    // The upper arms have no two-axis joint above them: untouched.
    for (const char* name : {"left_upper_arm", "right_upper_arm"})
      EXPECT_EQ(on.arm.rmse_deg(name), off.arm.rmse_deg(name)) << rig << " " << name;
  }
  EXPECT_LT(on_sum / 6, off_sum / 6 - 0.08) << "mean forearm RMSE over the rigs (deg)";
}

// Where the arm errors come from (printed, for the report): per IMU the
// calibrated mounting against the true one and the filter's sensor
// orientation against the truth over the scored session.
TEST(FusionAccuracy, PerImuDiagnostics) {
  const Rig rig = make_rig(kRigSeed, true);
  for (const Plan plan : {Plan::n_pose, Plan::two_pose, Plan::full}) {
    const Result& r = result(plan);
    ASSERT_FALSE(r.failed);
    ASSERT_EQ(r.mount_error.size(), rig.imus.size());
    std::printf(" plan %s: %s\n",
                plan == Plan::n_pose     ? "N-pose"
                : plan == Plan::two_pose ? "T+N-pose"
                                         : "full",
                r.messages.c_str());
    for (const auto& [name, v] : r.arm.sum)
      std::printf("  %-24s RMSE %.3f deg\n", name.c_str(), r.arm.rmse_deg(name));
    for (std::size_t i = 0; i < r.mag.size(); ++i)
      if (r.mag[i])
        std::printf("  %-12s hard iron fit %.2f %.2f %.2f uT (sigma %.3f, rms %.3f, %s)\n",
                    rig.imu_ids[i].c_str(), r.mag[i]->offset.x(), r.mag[i]->offset.y(),
                    r.mag[i]->offset.z(), r.mag[i]->offset_sigma, r.mag[i]->rms_residual,
                    r.mag[i]->ellipsoid ? "ellipsoid" : "sphere");
    for (std::size_t i = 0; i < r.mag_truth_sum.size(); ++i) {
      const Eigen::Vector3d b = r.mag_truth_sum[i] / r.mag_truth_n[i];
      const Eigen::Vector3d h = rig.imus[i].hard_iron();
      std::printf(
          "  %-12s mean reading - true field %.2f %.2f %.2f uT, true hard iron %.2f %.2f "
          "%.2f\n",
          rig.imu_ids[i].c_str(), b.x(), b.y(), b.z(), h.x(), h.y(), h.z());
    }
    for (std::size_t i = 0; i < rig.imus.size(); ++i) {
      std::printf(
          "  %-12s mount err %6.3f deg, cal heading %7.3f deg, sensor heading RMSE %6.3f "
          "deg (mean %6.3f), tilt RMSE %6.3f deg\n",
          rig.imu_ids[i].c_str(), r.mount_error[i] * kRad, r.mount_heading[i] * kRad,
          r.sensor[i].rmse_deg("heading"),
          r.heading_sum[i] / r.sensor[i].sum.at("heading").second * kRad,
          r.sensor[i].rmse_deg("tilt"));
      EXPECT_TRUE(std::isfinite(r.mount_error[i]));
    }
  }
}

// One seed pair says little about a calibration whose weak spots are
// random (where a transient field falls): the full plan over eight more
// rigs and sessions, every arm joint's RMSE printed, their mean asserted
// against the measured 0.911° (1.200° before the headings were
// re-referenced at the plan's end and the first heading became a median,
// 1.909° before the elbows' and wrists' two axes
// corrected the heading, 2.05° before the soft iron's rotation was aligned
// to gravity, 2.43° before the ellipsoid was preferred where the soft iron
// shows; without the heading innovation gate 2.79°; before the plan stood
// still first, replaced outlying headings and refit spoiled hard-iron
// fits: 3.86°). The largest that remain are upper arms, whose
// heading against the chest's no joint constrains.
TEST(FusionAccuracy, ArmJointsOverEightSeeds) {
  std::map<std::string, std::vector<double>> per_joint;
  for (std::uint64_t k = 1; k <= 8; ++k) {
    Result x;
    run(&x, true, Plan::full, 1000 + k, 50 + k);
    ASSERT_FALSE(::testing::Test::HasFatalFailure()) << "seeds " << 1000 + k << "/" << 50 + k;
    for (const auto& [name, v] : x.arm.sum) {
      per_joint[name].push_back(x.arm.rmse_deg(name));
    }
  }
  double sum = 0;
  int n = 0;
  for (const auto& [name, v] : per_joint) {
    std::printf("  %-16s", name.c_str());
    for (const double d : v) {
      std::printf(" %5.2f", d);
      sum += d;
      ++n;
    }
    std::printf("\n");
  }
  const double mean = sum / n;
  std::printf("  mean arm joint RMSE over 8 seeds: %.3f deg\n", mean);
  EXPECT_EQ(n, 48);
  EXPECT_LE(mean, 1.0);
}

TEST(FusionAccuracy, ArmJointVelocities) {
  const Result& r = result();
  ASSERT_FALSE(r.failed);
  for (const auto& [name, v] : r.arm_rate.sum) {
    const double truth_rms = rms(r.arm_rate_truth.at(name)) * kRad;
    std::printf("  %-24s angular velocity RMSE %.3f deg/s (true RMS %.1f deg/s)\n", name.c_str(),
                r.arm_rate.rmse_deg(name), truth_rms);
    EXPECT_LE(r.arm_rate.rmse_deg(name), kRateBoundDegS) << name;
  }
  for (const auto& [name, v] : r.wrist_lin.sum) {
    std::printf("  %-24s linear velocity RMSE %.3f m/s\n", name.c_str(), r.wrist_lin.rmse(name));
    EXPECT_LE(r.wrist_lin.rmse(name), kWristSpeedBoundMS) << name;
  }
}

}  // namespace
}  // namespace demtrack::sim
