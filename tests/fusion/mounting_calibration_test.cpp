// The multi-pose mounting solve: Wahba's fit on exact and inconsistent
// directions, its refusals, and the refinement of a fuser's body
// calibration from an N-pose and a T-pose — which recovers a mounting
// rotation about the vertical that one pose cannot tell from the heading
// (6D) or takes from a magnetometer's heading error (9D).
#include "fusion/mounting_calibration.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "fusion/elbow_axis_calibration.hpp"
#include "fusion/heading_rereference.hpp"

namespace demtrack::fusion {
namespace {

using Eigen::AngleAxisd;
using Eigen::Quaterniond;
using Eigen::Vector3d;

constexpr double kDeg = 3.14159265358979323846 / 180.0;

Quaterniond random_rotation(std::mt19937& rng) {
  std::normal_distribution<double> n;
  return Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized();
}

TEST(FitMounting, RecoversARotationFromTwoDirections) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 50; ++trial) {
    const Quaterniond r = random_rotation(rng);
    const Vector3d g1 = Vector3d(0.2, -0.1, 1).normalized();
    const Vector3d g2 = Vector3d(1, 0.3, -0.2).normalized();
    std::string error;
    const auto fit = fit_mounting({{r * g1, g1}, {r * g2, g2}}, 0.5, &error);
    ASSERT_TRUE(fit) << error;
    EXPECT_LT(fit->segment_to_sensor.angularDistance(r), 1e-12);
    EXPECT_LT(fit->residual, 1e-12);
    EXPECT_NEAR(fit->spread, std::acos(std::abs(g1.dot(g2))), 1e-12);
  }
}

TEST(FitMounting, LeastSquaresSplitsAnInconsistency) {
  // Two directions 90° apart in the segment frame but 80° apart in the
  // sensor frame: no rotation meets both, the fit leaves 5° on each.
  const Vector3d g1 = Vector3d::UnitZ(), g2 = Vector3d::UnitX();
  const Vector3d s1 = Vector3d::UnitZ();
  const Vector3d s2 = AngleAxisd(-10 * kDeg, Vector3d::UnitY()) * Vector3d::UnitX();
  std::string error;
  const auto fit = fit_mounting({{s1, g1}, {s2, g2}}, 0.5, &error);
  ASSERT_TRUE(fit) << error;
  EXPECT_NEAR(fit->residual, 5 * kDeg, 1e-9);
}

TEST(FitMounting, RefusesWhatDoesNotDetermineARotation) {
  std::string error;
  EXPECT_FALSE(fit_mounting({{Vector3d::UnitZ(), Vector3d::UnitZ()}}, 0.5, &error));
  EXPECT_EQ(error, "fewer than two directions");
  // Parallel and antiparallel directions leave the rotation about them free.
  const Vector3d a = Vector3d(0, 0.1, 1).normalized(), b = Vector3d(0, 0.12, 1).normalized();
  EXPECT_FALSE(fit_mounting({{a, a}, {b, b}}, 0.5, &error));
  EXPECT_EQ(error, "the directions are (nearly) parallel");
  EXPECT_FALSE(fit_mounting({{a, a}, {-a, -a}}, 0.5, &error));
  EXPECT_FALSE(fit_mounting({{a, a}, {Vector3d(NAN, 0, 1), Vector3d::UnitX()}}, 0.5, &error));
  EXPECT_EQ(error, "a non-finite or zero direction");
  EXPECT_FALSE(fit_mounting({{a, a}, {Vector3d::Zero(), Vector3d::UnitX()}}, 0.5, &error));
}

// A station of three IMUs: left forearm, right upper arm, chest. Each is
// strapped on with a known mounting error; the trainee faces `facing`
// (rad, ENU yaw of the body's forward... as the fuser's W relates to ENU).
struct Station {
  FuserConfig config;
  std::vector<Quaterniond> segment_to_sensor;  // the truth
  std::vector<double> mag_heading_error;       // rad, each magnetometer's constant error
  double facing = 0.3;                         // rad: W → ENU is yaw(facing)
};

Station station(bool use_magnetometer, bool five = false) {
  Station s;
  const skel::JointIndex segments[] = {
      skel::joint(skel::BodyJoint::left_forearm), skel::joint(skel::BodyJoint::right_upper_arm),
      skel::joint(skel::BodyJoint::chest), skel::joint(skel::BodyJoint::left_upper_arm),
      skel::joint(skel::BodyJoint::right_forearm)};
  const char* ids[] = {"imu-a", "imu-b", "imu-c", "imu-d", "imu-e"};
  for (int i = 0; i < (five ? 5 : 3); ++i) {
    ImuBinding b;
    b.device_id = ids[i];
    b.segment = segments[i];
    b.track.use_magnetometer = use_magnetometer;
    s.config.imus.push_back(b);
  }
  s.segment_to_sensor = {Quaterniond(AngleAxisd(0.2, Vector3d(0.3, -1, 0.4).normalized())),
                         Quaterniond(AngleAxisd(0.25, Vector3d(1, 0.5, -0.2).normalized())),
                         Quaterniond(AngleAxisd(0.15, Vector3d(-0.2, 0.4, 1).normalized()))};
  s.mag_heading_error = {6 * kDeg, -4 * kDeg, 2 * kDeg};
  if (five) {
    s.segment_to_sensor.push_back(
        Quaterniond(AngleAxisd(0.18, Vector3d(0.5, 1, -0.3).normalized())));
    s.segment_to_sensor.push_back(
        Quaterniond(AngleAxisd(0.22, Vector3d(-1, 0.2, 0.6).normalized())));
    s.mag_heading_error.push_back(1 * kDeg);
    s.mag_heading_error.push_back(-2 * kDeg);
  }
  return s;
}

// Each IMU's true orientation (sensor → ENU) in a posture.
std::vector<Quaterniond> truth(const Fuser& f, const Station& st, const anat::PostureAngles& p) {
  const auto seg = posture_orientations(f.skeleton(), p);
  std::vector<Quaterniond> q;
  for (std::size_t i = 0; i < st.config.imus.size(); ++i)
    q.push_back(AngleAxisd(st.facing, Vector3d::UnitZ()) * seg[st.config.imus[i].segment] *
                st.segment_to_sensor[i].conjugate());
  return q;
}

// Feeds both fusers the same 100 Hz samples from host time *t: a
// rotation at a constant rate in `move_s` from posture `from` to `to`
// (IMUs turning in place), then `to` held for `hold_s`. The magnetometers
// read the field turned by their heading error. Returns the last
// sample's time.
std::int64_t move(std::vector<Fuser*> fusers, const Station& st, const anat::PostureAngles& from,
                  const anat::PostureAngles& to, double move_s, double hold_s, std::int64_t* t) {
  const auto qa = truth(*fusers[0], st, from);
  const auto qb = truth(*fusers[0], st, to);
  const int n_move = static_cast<int>(std::lround(move_s * 100));
  const int n_hold = static_cast<int>(std::lround(hold_s * 100));
  std::vector<Vector3d> rate(qa.size(), Vector3d::Zero());  // rad/s, sensor frame
  for (std::size_t i = 0; i < qa.size() && n_move > 0; ++i) {
    const AngleAxisd d(qa[i].conjugate() * qb[i]);
    rate[i] = d.axis() * d.angle() / move_s;
  }
  std::int64_t last = *t;
  for (int k = 1; k <= n_move + n_hold; ++k, *t += 10'000'000) {
    const bool moving = k <= n_move;
    for (std::size_t i = 0; i < qa.size(); ++i) {
      const Quaterniond q =
          moving ? qa[i] * Quaterniond(AngleAxisd(rate[i].norm() * k * 0.01, rate[i].normalized()))
                 : qb[i];
      ImuSample s;
      s.device_id = st.config.imus[i].device_id;
      s.host_ns = *t;
      s.gyro = moving ? rate[i] : Vector3d::Zero();
      s.accel = q.conjugate() * Vector3d(0, 0, 9.80665);
      s.mag = q.conjugate() *
              (AngleAxisd(-st.mag_heading_error[i], Vector3d::UnitZ()) * Vector3d(0, 19.5, -44));
      for (Fuser* f : fusers) f->push(s);
    }
    last = *t;
  }
  return last;
}

// The largest error of a calibrated segment orientation against the
// posture over the station's IMUs.
double segment_error(const Fuser& f, const Station& st, const anat::PostureAngles& p,
                     std::int64_t t, std::size_t only = 99) {
  const auto want = posture_orientations(f.skeleton(), p);
  double worst = 0;
  for (std::size_t i = 0; i < st.config.imus.size(); ++i) {
    if (only != 99 && i != only) continue;
    const BodyCalibration::Imu& c = f.body_calibration().imus[i];
    const auto q = f.imu_track(i).at(t);
    if (!c.calibrated || !q) return 1e9;
    const Quaterniond seg =
        AngleAxisd(-c.heading, Vector3d::UnitZ()) * q->state.orientation * c.segment_to_sensor;
    worst = std::max(worst, seg.angularDistance(want[st.config.imus[i].segment]));
  }
  return worst;
}

// A pose neither calibration saw: arms forward, elbows bent.
anat::PostureAngles reach() {
  anat::PostureAngles p = anat::n_pose();
  for (auto& a : p.arms) {
    a.elevation = -0.3;
    a.azimuth = 1.2;
    a.elbow_flexion = 0.8;
    a.forearm_twist = 0.5;
  }
  return p;
}

// T-pose, N-pose (calibrate; `refined` also solves from both poses),
// then an unseen pose; the same samples go to a fuser calibrated from the
// N-pose only.
struct TwoPoseRun {
  std::vector<MultiPoseImuResult> refined;
  double reach_single = 0, reach_refined = 0;  // rad, arm IMUs in the unseen pose
  double mount_single = 0, mount_refined = 0;  // rad, worst arm IMU mounting error
};

TwoPoseRun two_pose_run(const Station& st) {
  TwoPoseRun r;
  Fuser single(st.config), refined(st.config);
  std::int64_t t = 1'000'000'000;
  const std::int64_t tt = move({&single, &refined}, st, anat::t_pose(), anat::t_pose(), 0, 4.0, &t);
  const auto cap_t = capture_static_pose(refined, anat::t_pose(), tt);
  const std::int64_t tn =
      move({&single, &refined}, st, anat::t_pose(), anat::n_pose(), 1.0, 4.0, &t);
  EXPECT_FALSE(single.calibrate(anat::n_pose(), tn));
  EXPECT_FALSE(refined.calibrate(anat::n_pose(), tn));
  r.refined = refine_mounting(refined, {cap_t, capture_static_pose(refined, anat::n_pose(), tn)});
  for (const auto& x : r.refined) EXPECT_FALSE(x.heading_outlier) << "errors of a few degrees stay";
  for (std::size_t i = 0; i < 2; ++i) {
    r.mount_single = std::max(r.mount_single,
                              single.body_calibration().imus[i].segment_to_sensor.angularDistance(
                                  st.segment_to_sensor[i]));
    r.mount_refined = std::max(r.mount_refined,
                               refined.body_calibration().imus[i].segment_to_sensor.angularDistance(
                                   st.segment_to_sensor[i]));
  }
  const std::int64_t tr = move({&single, &refined}, st, anat::n_pose(), reach(), 1.0, 2.0, &t);
  for (std::size_t i = 0; i < 2; ++i) {
    r.reach_single = std::max(r.reach_single, segment_error(single, st, reach(), tr, i));
    r.reach_refined = std::max(r.reach_refined, segment_error(refined, st, reach(), tr, i));
  }
  return r;
}

TEST(RefineMounting, SixDimensionalImusGetTheirMountingYawFromTwoPoses) {
  // 6D: no magnetometer, so the N-pose alone cannot see the mounting's
  // rotation about the vertical; the T-pose adds it.
  const Station st = station(false);
  const TwoPoseRun r = two_pose_run(st);
  ASSERT_EQ(r.refined.size(), 3u);
  EXPECT_TRUE(r.refined[0].refined) << r.refined[0].why_not;
  EXPECT_TRUE(r.refined[1].refined) << r.refined[1].why_not;
  // The chest stays upright in both poses: left to the single-pose result.
  EXPECT_FALSE(r.refined[2].refined);
  EXPECT_EQ(r.refined[2].why_not, "the directions are (nearly) parallel");
  EXPECT_GT(r.mount_single, 3 * kDeg);
  EXPECT_LT(r.mount_refined, 0.05 * kDeg);
  EXPECT_GT(r.reach_single, 3 * kDeg);
  EXPECT_LT(r.reach_refined, 0.05 * kDeg);
}

TEST(RefineMounting, NineDimensionalHeadingErrorsGoToTheHeadingNotTheMounting) {
  // 9D with a constant heading error per magnetometer: the shared heading
  // of the single pose puts each IMU's error into its mounting, which is
  // then wrong in any other pose; two poses keep the mounting right and
  // give each IMU its own heading.
  const Station st = station(true);
  const TwoPoseRun r = two_pose_run(st);
  EXPECT_TRUE(r.refined[0].refined && r.refined[1].refined);
  EXPECT_GT(r.mount_single, 3 * kDeg);
  EXPECT_LT(r.mount_refined, 0.05 * kDeg);
  EXPECT_GT(r.reach_single, 3 * kDeg);
  EXPECT_LT(r.reach_refined, 0.05 * kDeg);
  // Heading: W → the IMU's earth frame, facing plus its own error.
  for (std::size_t i = 0; i < 2; ++i)
    EXPECT_NEAR(std::remainder(r.refined[i].heading - st.facing - st.mag_heading_error[i],
                               2 * 3.14159265358979323846),
                0.0, 0.05 * kDeg)
        << i;
}

TEST(RefineMounting, AHeadingFarOffTheOthersIsReplacedByTheirMedian) {
  // Four refined 9D arm IMUs: three within a few degrees, one 25° off (a
  // tool near it while the poses were held).
  Station st = station(true, true);
  st.mag_heading_error = {25 * kDeg, -4 * kDeg, 2 * kDeg, 1 * kDeg, -2 * kDeg};
  Fuser f(st.config);
  std::int64_t t = 1'000'000'000;
  const std::int64_t tt = move({&f}, st, anat::t_pose(), anat::t_pose(), 0, 4.0, &t);
  const auto cap_t = capture_static_pose(f, anat::t_pose(), tt);
  const std::int64_t tn = move({&f}, st, anat::t_pose(), anat::n_pose(), 1.0, 4.0, &t);
  EXPECT_FALSE(f.calibrate(anat::n_pose(), tn));
  const auto r = refine_mounting(f, {cap_t, capture_static_pose(f, anat::n_pose(), tn)});
  ASSERT_EQ(r.size(), 5u);
  const std::size_t arms[] = {0, 1, 3, 4};
  for (const std::size_t i : arms) ASSERT_TRUE(r[i].refined) << i << ": " << r[i].why_not;
  // The median of −4°, 1°, −2°, 25° (facing added) is −0.5°.
  const double median = st.facing - 0.5 * kDeg;
  ASSERT_TRUE(r[0].heading_outlier);
  EXPECT_NEAR(*r[0].heading_outlier, 25.5 * kDeg, 0.05 * kDeg);
  EXPECT_NEAR(f.body_calibration().imus[0].heading, median, 0.05 * kDeg);
  for (const std::size_t i : {1u, 3u, 4u}) {
    EXPECT_FALSE(r[i].heading_outlier) << i;
    EXPECT_NEAR(std::remainder(r[i].heading - st.facing - st.mag_heading_error[i],
                               2 * 3.14159265358979323846),
                0.0, 0.05 * kDeg)
        << i;
  }
  // The mounting itself is the gravity solve's, untouched.
  EXPECT_LT(f.body_calibration().imus[0].segment_to_sensor.angularDistance(st.segment_to_sensor[0]),
            0.05 * kDeg);
}

TEST(RefineMounting, InconsistentPosesKeepTheSinglePoseCalibration) {
  // The "T-pose" capture was taken in the N-pose (the trainee did not
  // move): the fit has no spread and nothing changes.
  const Station st = station(true);
  Fuser f(st.config);
  std::int64_t clock = 1'000'000'000;
  const std::int64_t t = move({&f}, st, anat::n_pose(), anat::n_pose(), 0, 4.0, &clock);
  ASSERT_FALSE(f.calibrate(anat::n_pose(), t));
  const BodyCalibration before = f.body_calibration();
  const auto cap = capture_static_pose(f, anat::n_pose(), t);
  StaticPoseCapture claimed_t = cap;
  claimed_t.posture = anat::t_pose();
  const auto r = refine_mounting(f, {claimed_t, cap});
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_FALSE(r[i].refined) << i;
    EXPECT_EQ(f.body_calibration().imus[i].segment_to_sensor.coeffs(),
              before.imus[i].segment_to_sensor.coeffs());
    EXPECT_EQ(f.body_calibration().imus[i].heading, before.imus[i].heading);
  }
  // Arms: the segment directions are 90° apart but the sensor saw one
  // direction twice, so the residual is far above the limit.
  EXPECT_EQ(r[0].why_not, "the poses disagree (residual above the limit)");
  EXPECT_GT(r[0].fit.residual, 0.5);
  // One capture only.
  const auto one = refine_mounting(f, {cap});
  EXPECT_EQ(one[0].why_not, "fewer than two static poses");
}

TEST(RereferenceHeadings, AFieldThatTurnedAnImuAtThePosesLeavesNoHeadingErrorOnceItIsGone) {
  // While the poses are held (and the filters form their first heading),
  // a field from the side turns IMU 0's magnetometer heading by 8° more
  // than its own constant error; then it goes, and the filter's heading
  // follows over the next minute. The calibration taken at the poses
  // carries the 8° unless the headings are re-referenced.
  const Station st = station(true);
  Station disturbed = st;
  disturbed.mag_heading_error[0] += 8 * kDeg;
  Fuser plain(st.config), rereferenced(st.config);
  std::int64_t t = 1'000'000'000;
  const std::int64_t tt =
      move({&plain, &rereferenced}, disturbed, anat::t_pose(), anat::t_pose(), 0, 4.0, &t);
  std::vector<StaticPoseCapture> caps = {capture_static_pose(rereferenced, anat::t_pose(), tt)};
  const std::int64_t tn =
      move({&plain, &rereferenced}, disturbed, anat::t_pose(), anat::n_pose(), 1.0, 4.0, &t);
  caps.push_back(capture_static_pose(rereferenced, anat::n_pose(), tn));
  ASSERT_TRUE(caps[0].heading_offset[0] && caps[1].heading_offset[0]);
  for (Fuser* f : {&plain, &rereferenced}) {
    EXPECT_FALSE(f->calibrate(anat::n_pose(), tn));
    refine_mounting(*f, caps);
  }
  const auto refined = refine_mounting(rereferenced, caps);
  move({&plain, &rereferenced}, st, anat::n_pose(), anat::n_pose(), 0, 60.0, &t);
  const double change = rereference_headings(rereferenced, caps, refined);
  EXPECT_NEAR(change, 8 * kDeg, 0.5 * kDeg);
  const std::int64_t tr = move({&plain, &rereferenced}, st, anat::n_pose(), reach(), 1.0, 2.0, &t);
  EXPECT_GT(segment_error(plain, st, reach(), tr, 0), 6 * kDeg);
  EXPECT_LT(segment_error(rereferenced, st, reach(), tr, 0), 0.5 * kDeg);
  // The undisturbed IMUs' filters did not move: their headings stay.
  EXPECT_LT(segment_error(rereferenced, st, reach(), tr, 1), 0.1 * kDeg);
  EXPECT_NEAR(rereferenced.body_calibration().imus[1].heading,
              plain.body_calibration().imus[1].heading, 0.05 * kDeg);
}

TEST(RereferenceHeadings, SixDimensionalImusAreLeftAlone) {
  const Station st = station(false);
  Fuser f(st.config);
  std::int64_t t = 1'000'000'000;
  const std::int64_t tn = move({&f}, st, anat::n_pose(), anat::n_pose(), 0, 4.0, &t);
  ASSERT_FALSE(f.calibrate(anat::n_pose(), tn));
  const auto cap = capture_static_pose(f, anat::n_pose(), tn);
  for (const auto& h : cap.heading_offset) EXPECT_FALSE(h);
  const BodyCalibration before = f.body_calibration();
  EXPECT_EQ(rereference_headings(f, {cap}, {}), 0.0);
  for (std::size_t i = 0; i < 3; ++i)
    EXPECT_EQ(f.body_calibration().imus[i].heading, before.imus[i].heading);
}

}  // namespace
}  // namespace demtrack::fusion
