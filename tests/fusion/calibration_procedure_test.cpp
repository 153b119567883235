// The calibration procedure on synthetic device data: the plan's timing,
// the averaging windows (transitions outside them never reach the
// captures; each glove sample counts once however many ticks see it), the
// static calibration at the window's end, and messages for missing
// devices that do not stop the others.
#include "fusion/calibration_procedure.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>

#include "fusion/elbow_axis_calibration.hpp"

namespace demtrack::fusion {
namespace {

using skel::Side;

std::int64_t ns(double s) { return static_cast<std::int64_t>(std::llround(s * 1e9)); }

constexpr std::int64_t kStart = 5'000'000'000;  // the plan starts 5 s into the host clock
constexpr std::int64_t kTick = 1'000'000;       // 1 kHz output

TEST(CalibrationPlan, StandardSteps) {
  const CalibrationPlan p = CalibrationPlan::standard();
  ASSERT_EQ(p.steps.size(), 5u);
  EXPECT_EQ(p.steps[0].kind, CalibrationStepKind::body_n_pose);
  EXPECT_EQ(p.steps[0].duration_s, 4.0);
  const HandCalibrationPose poses[] = {HandCalibrationPose::open, HandCalibrationPose::grip,
                                       HandCalibrationPose::fist, HandCalibrationPose::spread};
  for (int k = 0; k < 4; ++k) {
    EXPECT_EQ(p.steps[1 + k].kind, CalibrationStepKind::hand_pose);
    EXPECT_EQ(p.steps[1 + k].hand_pose, poses[k]);
    EXPECT_EQ(p.steps[1 + k].duration_s, 1.2);
  }
  EXPECT_DOUBLE_EQ(p.duration_s(), 8.8);
  const CalibrationPlan f = CalibrationPlan::standard(true);
  ASSERT_EQ(f.steps.size(), 6u);
  EXPECT_EQ(f.steps[5].kind, CalibrationStepKind::elbow_flexion);
  EXPECT_EQ(f.steps[5].duration_s, 4.0);
  EXPECT_DOUBLE_EQ(f.duration_s(), 12.8);
  for (const CalibrationStep& s : f.steps) {
    // One sentence: ends with a full stop and has no other.
    ASSERT_FALSE(s.instruction.empty());
    EXPECT_EQ(s.instruction.back(), '.') << s.instruction;
    EXPECT_EQ(s.instruction.find('.'), s.instruction.size() - 1) << s.instruction;
    EXPECT_LT(s.settle_fraction, s.end_fraction);
  }
  EXPECT_EQ(to_string(CalibrationStatus::running), "running");
  EXPECT_EQ(to_string(CalibrationStatus::done), "done");
  EXPECT_EQ(to_string(CalibrationStatus::failed), "failed");
}

// A station: IMUs on the left forearm and right upper arm, gloves as asked.
struct Station {
  FuserConfig config;
  std::vector<Eigen::Quaterniond> imu_orientation;  // sensor → ENU, constant
};

Station station(bool left_glove, bool right_glove, bool silent_imu = false) {
  Station s;
  ImuBinding b;
  b.device_id = "imu-a";
  b.segment = skel::joint(skel::BodyJoint::left_forearm);
  s.config.imus.push_back(b);
  b.device_id = "imu-b";
  b.segment = skel::joint(skel::BodyJoint::right_upper_arm);
  s.config.imus.push_back(b);
  if (silent_imu) {
    b.device_id = "imu-c";
    b.segment = skel::joint(skel::BodyJoint::right_forearm);
    s.config.imus.push_back(b);
  }
  if (left_glove) s.config.gloves.push_back({"glove-l", Side::left});
  if (right_glove) s.config.gloves.push_back({"glove-r", Side::right});
  s.imu_orientation = {
      Eigen::Quaterniond(Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, -2, 0.5).normalized())),
      Eigen::Quaterniond(Eigen::AngleAxisd(2.0, Eigen::Vector3d(0.3, 1, 1).normalized()))};
  return s;
}

ImuSample static_imu(const std::string& id, const Eigen::Quaterniond& q, std::int64_t t) {
  ImuSample s;
  s.device_id = id;
  s.host_ns = t;
  s.gyro = Eigen::Vector3d::Zero();
  s.accel = q.conjugate() * Eigen::Vector3d(0, 0, 9.80665);
  s.mag = q.conjugate() * Eigen::Vector3d(0, 19.5, -44.0);
  return s;
}

// Drives a procedure over [start, end) at 1 kHz: IMUs at 100 Hz, gloves
// whenever `glove_at` says so; `on_tick` sees the fuser after each update.
struct Feed {
  std::vector<std::pair<std::int64_t, double>> glove_schedule;  // host ns, index_near value
  std::vector<std::string> silent;                              // glove ids that send nothing
  Eigen::Vector3d imu_b_gyro = Eigen::Vector3d::Zero();         // rad/s added to imu-b's gyro
};

void drive(Fuser& fuser, CalibrationProcedure& proc, const Station& st, const Feed& run,
           std::int64_t end, const std::function<void(std::int64_t)>& on_tick = {}) {
  std::size_t next_glove = 0;
  std::int64_t next_imu = kStart - 500'000'000;  // IMUs run before the plan starts
  for (std::int64_t t = kStart - 500'000'000; t < end; t += kTick) {
    while (next_imu <= t) {
      for (std::size_t i = 0; i < 2; ++i) {
        ImuSample s = static_imu(st.config.imus[i].device_id, st.imu_orientation[i], next_imu);
        if (i == 1) s.gyro = *s.gyro + run.imu_b_gyro;
        fuser.push(s);
      }
      next_imu += 10'000'000;
    }
    while (next_glove < run.glove_schedule.size() && run.glove_schedule[next_glove].first <= t) {
      for (const GloveBinding& g : st.config.gloves) {
        if (std::find(run.silent.begin(), run.silent.end(), g.device_id) != run.silent.end())
          continue;
        GloveSample s;
        s.device_id = g.device_id;
        s.hand = g.side == Side::left ? Hand::left : Hand::right;
        s.host_ns = run.glove_schedule[next_glove].first;
        s.set(GloveSensor::index_near, 0, run.glove_schedule[next_glove].second);
        fuser.push(s);
      }
      ++next_glove;
    }
    if (t >= kStart) proc.update(fuser, t);
    if (on_tick) on_tick(t);
  }
}

// Window [w0, w1] of step i of the standard plan, host ns (as documented:
// boundaries from the cumulative durations, fractions of the step).
std::pair<std::int64_t, std::int64_t> window(const CalibrationPlan& p, std::size_t i) {
  double a = 0;
  for (std::size_t k = 0; k < i; ++k) a += p.steps[k].duration_s;
  const std::int64_t s0 = kStart + ns(a), s1 = kStart + ns(a + p.steps[i].duration_s);
  const auto span = static_cast<double>(s1 - s0);
  return {s0 + std::llround(p.steps[i].settle_fraction * span),
          s0 + std::llround(p.steps[i].end_fraction * span)};
}

// Glove reports every 5 ms and 21 ms alternately (irregular, so a mean
// over ticks would weigh them unequally); in each pose's window the values
// alternate between pose_value ± 0.04, outside it they are 0.99 (the hand
// moving between poses).
Feed glove_run(const CalibrationPlan& p, const double (&pose_value)[4],
               std::array<double, 4>* sample_mean) {
  Feed r;
  std::array<double, 4> sum{};
  std::array<int, 4> n{};
  bool odd = false;
  for (std::int64_t t = kStart; t < kStart + ns(p.duration_s());
       t += odd ? 21'000'000 : 5'000'000) {
    odd = !odd;
    double v = 0.99;
    for (int k = 0; k < 4; ++k) {
      const auto [w0, w1] = window(p, 1 + static_cast<std::size_t>(k));
      if (t >= w0 && t <= w1) {
        v = pose_value[k] + (odd ? 0.04 : -0.04);
        sum[static_cast<std::size_t>(k)] += v;
        ++n[static_cast<std::size_t>(k)];
      }
    }
    r.glove_schedule.emplace_back(t, v);
  }
  for (std::size_t k = 0; k < 4; ++k) (*sample_mean)[k] = sum[k] / n[k];
  return r;
}

TEST(CalibrationProcedure, AveragesEachGloveSampleOnceInsideTheWindows) {
  const CalibrationPlan plan = CalibrationPlan::standard();
  const Station st = station(true, true);
  Fuser fuser(st.config);
  CalibrationProcedure proc(plan, kStart);
  const double values[4] = {0.1, 0.45, 0.8, 0.12};  // open, grip, fist, spread
  std::array<double, 4> mean{};
  const Feed run = glove_run(plan, values, &mean);
  drive(fuser, proc, st, run, kStart + ns(plan.duration_s()) + kTick);
  EXPECT_EQ(proc.status(), CalibrationStatus::done);
  EXPECT_TRUE(proc.messages().empty()) << proc.messages().front();
  EXPECT_EQ(proc.step(), plan.steps.size());
  for (const Side side : {Side::left, Side::right}) {
    const GloveCalibration& g = fuser.glove_calibration(side);
    ASSERT_TRUE(g.calibrated());
    // index_near is a flexion sensor: knots at the open, grip and fist
    // means (sorted by value), each the plain mean of the samples in the
    // window — not 0.99 from the transitions, not weighted by ticks.
    const auto& curve = g.curve(GloveSensor::index_near);
    ASSERT_EQ(curve.size(), 3u);
    EXPECT_NEAR(curve[0].first, mean[0], 1e-12);
    EXPECT_NEAR(curve[1].first, mean[1], 1e-12);
    EXPECT_NEAR(curve[2].first, mean[2], 1e-12);
    EXPECT_NEAR(mean[0], 0.1, 0.041);  // the alternation roughly cancels
  }
}

TEST(CalibrationProcedure, BodyCalibrationAtTheEndOfTheNPoseWindow) {
  const CalibrationPlan plan = CalibrationPlan::standard();
  const Station st = station(false, true);
  Fuser fuser(st.config);
  CalibrationProcedure proc(plan, kStart);
  const double values[4] = {0.1, 0.45, 0.8, 0.12};
  std::array<double, 4> mean{};
  const auto [w0, w1] = window(plan, 0);
  std::int64_t first_calibrated = -1;
  std::vector<double> progress;
  drive(fuser, proc, st, glove_run(plan, values, &mean), kStart + ns(plan.duration_s()) + kTick,
        [&](std::int64_t t) {
          if (first_calibrated < 0 && fuser.body_calibration().imus[0].calibrated)
            first_calibrated = t;
          if (t == kStart + ns(1.0) || t == kStart + ns(3.0) || t == kStart + ns(4.6))
            progress.push_back(proc.step_progress(t) + static_cast<double>(proc.step()));
        });
  EXPECT_EQ(first_calibrated, w1);
  EXPECT_GT(w1, w0);
  // step index + fraction: N-pose at 1 s and 3 s, then 'open' at 4.6 s.
  ASSERT_EQ(progress.size(), 3u);
  EXPECT_NEAR(progress[0], 0.25, 1e-9);
  EXPECT_NEAR(progress[1], 0.75, 1e-9);
  EXPECT_NEAR(progress[2], 1.5, 1e-9);
  ASSERT_EQ(proc.status(), CalibrationStatus::done);
  // The calibration makes each IMU's segment read the N-pose.
  const auto expected = posture_orientations(fuser.skeleton(), anat::n_pose());
  for (std::size_t i = 0; i < 2; ++i) {
    const BodyCalibration::Imu& c = fuser.body_calibration().imus[i];
    ASSERT_TRUE(c.calibrated);
    const auto q = fuser.imu_track(i).at(w1);
    ASSERT_TRUE(q);
    const Eigen::Quaterniond seg = Eigen::AngleAxisd(-c.heading, Eigen::Vector3d::UnitZ()) *
                                   q->state.orientation * c.segment_to_sensor;
    EXPECT_LT(seg.angularDistance(expected[st.config.imus[i].segment]), 1e-9) << i;
  }
}

TEST(CalibrationProcedure, MissingDevicesAreReportedWithoutStoppingTheOthers) {
  const CalibrationPlan plan = CalibrationPlan::standard();
  Station st = station(false, true, /*silent_imu=*/true);
  st.config.gloves.push_back({"glove-l-silent", Side::left});  // bound, never sends
  Fuser fuser(st.config);
  CalibrationProcedure proc(plan, kStart);
  const double values[4] = {0.1, 0.45, 0.8, 0.12};
  std::array<double, 4> mean{};
  Feed feed = glove_run(plan, values, &mean);
  feed.silent = {"glove-l-silent"};
  drive(fuser, proc, st, feed, kStart + ns(plan.duration_s()) + kTick);
  EXPECT_EQ(proc.status(), CalibrationStatus::failed);
  const std::vector<std::string> expected = {
      "N-pose: calibration: no data from imu-c", "glove left: no samples during 'open'",
      "glove left: no samples during 'grip'",    "glove left: no samples during 'fist'",
      "glove left: no samples during 'spread'",  "glove left: no samples, not calibrated",
  };
  EXPECT_EQ(proc.messages(), expected);
  EXPECT_TRUE(fuser.body_calibration().imus[0].calibrated);
  EXPECT_TRUE(fuser.body_calibration().imus[1].calibrated);
  EXPECT_FALSE(fuser.body_calibration().imus[2].calibrated);
  EXPECT_TRUE(fuser.glove_calibration(Side::right).calibrated());
  EXPECT_FALSE(fuser.glove_calibration(Side::left).calibrated());
}

TEST(CalibrationProcedure, StatusRunsUntilTheLastStepEnds) {
  const CalibrationPlan plan = CalibrationPlan::standard();
  const Station st = station(false, true);
  Fuser fuser(st.config);
  CalibrationProcedure proc(plan, kStart);
  EXPECT_EQ(proc.update(fuser, kStart - kTick), CalibrationStatus::running);  // before the start
  EXPECT_EQ(proc.step(), 0u);
  const std::int64_t end = kStart + ns(plan.duration_s());
  const double values[4] = {0.1, 0.45, 0.8, 0.12};
  std::array<double, 4> mean{};
  drive(fuser, proc, st, glove_run(plan, values, &mean), end);  // ticks < end
  EXPECT_EQ(proc.status(), CalibrationStatus::running);
  EXPECT_EQ(proc.step(), plan.steps.size() - 1);
  EXPECT_FALSE(fuser.glove_calibration(Side::right).calibrated());
  EXPECT_EQ(proc.update(fuser, end), CalibrationStatus::done);
  EXPECT_TRUE(fuser.glove_calibration(Side::right).calibrated());
  EXPECT_EQ(proc.step_progress(end + kTick), 1.0);
}

TEST(CalibrationProcedure, EmptyPlanIsDoneAtOnce) {
  CalibrationProcedure proc(CalibrationPlan{}, kStart);
  EXPECT_EQ(proc.status(), CalibrationStatus::done);
  Fuser fuser(FuserConfig{});
  EXPECT_EQ(proc.update(fuser, kStart), CalibrationStatus::done);
}

TEST(CalibrationPlan, FullPlanStartsStandingStill) {
  const CalibrationPlan p = CalibrationPlan::full();
  ASSERT_GE(p.steps.size(), 2u);
  EXPECT_EQ(p.steps[0].kind, CalibrationStepKind::stand_still);
  EXPECT_EQ(p.steps[0].duration_s, 3.0);
  EXPECT_EQ(p.steps[1].kind, CalibrationStepKind::mag_rotation);
  EXPECT_EQ(CalibrationPlan::named("full")->steps.size(), p.steps.size());
}

TEST(CalibrationProcedure, StandStillNotesAnImuThatWasNotAtRest) {
  CalibrationPlan plan;
  plan.steps = {CalibrationPlan::full().steps[0]};
  const Station st = station(false, false);
  {
    Fuser fuser(st.config);
    CalibrationProcedure proc(plan, kStart);
    drive(fuser, proc, st, {}, kStart + ns(plan.duration_s()) + kTick);
    EXPECT_EQ(proc.status(), CalibrationStatus::done);
    EXPECT_TRUE(proc.notes().empty()) << proc.notes()[0];
    EXPECT_TRUE(fuser.imu_track(0).filter().at_rest());
  }
  // imu-b turns at 5 °/s throughout: not rest (far beyond any bias).
  Feed turning;
  turning.imu_b_gyro = Eigen::Vector3d(0, 0, 5 * 3.14159265358979323846 / 180);
  Fuser fuser(st.config);
  CalibrationProcedure proc(plan, kStart);
  drive(fuser, proc, st, turning, kStart + ns(plan.duration_s()) + kTick);
  EXPECT_EQ(proc.status(), CalibrationStatus::done);  // a note, not a failure
  ASSERT_EQ(proc.notes().size(), 1u);
  EXPECT_EQ(proc.notes()[0],
            "stand still: imu imu-b was not at rest, its gyro bias is estimated in motion only");
}

TEST(CalibrationProcedure, ElbowStepWithoutMotionSaysSo) {
  // Static IMUs: the elbow step finds no motion and reports each side
  // whose upper arm and forearm are both bound (none here: one IMU each
  // side), then a station with both on the left.
  CalibrationPlan plan = CalibrationPlan::standard(true);
  Station st = station(false, true);
  st.config.imus[1].segment = skel::joint(skel::BodyJoint::left_upper_arm);
  Fuser fuser(st.config);
  CalibrationProcedure proc(plan, kStart);
  const double values[4] = {0.1, 0.45, 0.8, 0.12};
  std::array<double, 4> mean{};
  drive(fuser, proc, st, glove_run(plan, values, &mean), kStart + ns(plan.duration_s()) + kTick);
  EXPECT_EQ(proc.status(), CalibrationStatus::failed);
  ASSERT_EQ(proc.messages().size(), 1u);
  EXPECT_EQ(proc.messages()[0].rfind("elbow left: too little elbow motion (rms 0.000", 0), 0u)
      << proc.messages()[0];
}

}  // namespace
}  // namespace demtrack::fusion
