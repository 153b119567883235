// `demtrack accuracy` on recordings written here from a simulated session's
// truth (frames = truth, or truth with a known error) and on a real
// `demtrack sim` session: zero for equal frames, a constant offset on one
// joint scores that angle there only, the calibration's end from /events
// and --from, nearest pairing, non-finite frames counted, exit codes 1 and
// 2, the JSON keys.
#include "daemon/cli/accuracy_command.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <functional>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

#include "daemon/cli/sim_command.hpp"
#include "daemon/station/recording_sink.hpp"
#include "fusion/calibration_procedure.hpp"
#include "sim/motion/motion_library.hpp"
#include "tests/daemon/replay_commands_fixture.hpp"

namespace demtrack::daemon {
namespace {

constexpr std::int64_t kStart = 1'000'000'000;  // the recording's first message
constexpr std::int64_t kPeriod = 20'000'000;    // 50 Hz frames
constexpr double kDeg = 3.14159265358979323846 / 180.0;
// The standard plan's length: the calibration event at kStart ends here.
const double kCalibrationS = fusion::CalibrationPlan::standard().duration_s();
// What `demtrack sim` performs by default (the daemon's plan).
const double kDefaultPlanS = fusion::CalibrationPlan::full().duration_s();

struct Session {
  double seconds = 12;
  bool truth = true;
  bool calibration = true;
  std::int64_t truth_shift_ns = 0;
  /// Applied to each /frames record (a copy of the truth) before writing.
  std::function<void(mcap::FrameRecord&)> edit;
};

// Sets joint `name`'s rotation to q · offset (in the joint's frame),
// keeping its translation.
void offset_joint(mcap::FrameRecord& f, std::string_view name, const Eigen::Quaterniond& offset) {
  for (mcap::JointState& js : f.joints) {
    if (js.name != name) continue;
    const dem::DualQuat s = dem::exp(dem::Dem{Eigen::Vector3d(js.pose[0], js.pose[1], js.pose[2]),
                                              Eigen::Vector3d(js.pose[3], js.pose[4], js.pose[5])});
    const dem::Dem e =
        dem::log(dem::from_rotation_translation(s.real * offset, dem::translation(s)));
    js.pose = {e.rot.x(), e.rot.y(), e.rot.z(), e.lin.x(), e.lin.y(), e.lin.z()};
  }
}

// A number of the command's JSON, read with a real parser: at the top level,
// or inside `inside` (a top-level object such as "hand_position_rmse_mm", or
// a joint of "joints"); NaN when absent, null or not JSON.
double json_number_at(const std::string& text, const std::string& key,
                      const std::string& inside = "") {
  constexpr double kNone = std::numeric_limits<double>::quiet_NaN();
  const auto j = nlohmann::json::parse(text, nullptr, false);
  if (j.is_discarded()) return kNone;
  const nlohmann::json* object = &j;
  if (!inside.empty()) {
    if (j.contains(inside))
      object = &j[inside];
    else if (j.contains("joints") && j["joints"].contains(inside))
      object = &j["joints"][inside];
    else
      return kNone;
  }
  const auto it = object->find(key);
  return it != object->end() && it->is_number() ? it->get<double>() : kNone;
}

struct AccuracyCommand : test::RecordingFiles {
  // A session's truth written the way `demtrack sim` writes it: /frames
  // and /ground_truth of equal t_ns (the raw writer, so a test can store
  // what the Recorder would refuse), the calibration event at kStart.
  std::string write_session(const std::string& name, const Session& s) const {
    std::string p = path(name);
    auto w = mcap::Writer::open_file(p, mcap::WriterOptions{});
    const auto schema = w->add_schema("demtrack.Frame", "demtrack.layout", "frame.v1");
    const auto frames = w->add_channel(schema, "/frames", "demtrack.frame.v1");
    const auto truth = s.truth ? w->add_channel(schema, "/ground_truth", "demtrack.frame.v1") : 0;
    const auto events = w->add_channel(0, "/events", "json");
    if (s.calibration) {
      const std::string e = "{\"t_ns\":" + std::to_string(kStart) +
                            ",\"kind\":\"state\",\"source\":\"calibration\",\"message\":\"start "
                            "standard\"}";
      w->write_message(events, 0, kStart, kStart,
                       std::span(reinterpret_cast<const std::uint8_t*>(e.data()), e.size()),
                       kStart);
    }
    const skel::Skeleton sk = skel::Skeleton::from_measurements({});
    const auto motion = sim::make_session(7, s.seconds);
    std::uint32_t seq = 0;
    for (std::int64_t t = kStart; t <= kStart + static_cast<std::int64_t>(s.seconds * 1e9);
         t += kPeriod) {
      const double ts = static_cast<double>(t - kStart) * 1e-9;
      mcap::FrameRecord rec =
          to_frame_record(truth_frame(sim::truth_at(*motion, sk, ts), sk, t), sk);
      if (truth) {
        mcap::FrameRecord shifted = rec;
        shifted.t_ns += s.truth_shift_ns;
        const auto b = mcap::encode_frame_v1(shifted);
        w->write_message(truth, seq, static_cast<std::uint64_t>(shifted.t_ns),
                         static_cast<std::uint64_t>(shifted.t_ns), b, t);
      }
      if (s.edit) s.edit(rec);
      const auto b = mcap::encode_frame_v1(rec);
      w->write_message(frames, seq++, static_cast<std::uint64_t>(t), static_cast<std::uint64_t>(t),
                       b, t);
    }
    EXPECT_TRUE(w->close());
    return p;
  }

  int run(const std::string& file, bool json = true, std::optional<double> from = std::nullopt) {
    AccuracyOptions o;
    o.input = file;
    o.json = json;
    o.from_s = from;
    out_.str("");
    err_.str("");
    return run_accuracy(o, out_, err_);
  }
  std::string out() const { return out_.str(); }
  std::string err() const { return err_.str(); }

  std::ostringstream out_, err_;
};

TEST_F(AccuracyCommand, FramesEqualToTheTruthScoreZero) {
  const std::string p = write_session("equal.mcap", {});
  ASSERT_EQ(run(p), 0) << err();
  const std::string j = out();
  EXPECT_LT(json_number_at(j, "arm_rmse_deg"), 1e-6) << j;
  EXPECT_LT(json_number_at(j, "finger_rmse_deg"), 1e-6);
  EXPECT_LT(json_number_at(j, "arm_velocity_rmse_dps"), 1e-6);
  EXPECT_LT(json_number_at(j, "finger_velocity_rmse_dps"), 1e-6);
  EXPECT_LT(json_number_at(j, "left_wrist", "hand_position_rmse_mm"), 1e-6);
  EXPECT_GT(json_number_at(j, "moving_fingers"), 0);
  // The session moves the arms: the truth's speeds are there beside the zeros.
  EXPECT_GT(json_number_at(j, "true_rms_speed_dps", "right_forearm"), 1);
  // From the calibration's end (8.8 s) to 12 s at 50 Hz: 161 pairs, all equal.
  EXPECT_NEAR(json_number_at(j, "from_s"), kCalibrationS, 1e-9);
  EXPECT_EQ(json_number_at(j, "frames"), 161);
  EXPECT_EQ(json_number_at(j, "paired_exact"), 161);
  EXPECT_EQ(json_number_at(j, "non_finite"), 0);
}

TEST_F(AccuracyCommand, JsonHasTheDocumentedKeys) {
  const std::string p = write_session("keys.mcap", {});
  ASSERT_EQ(run(p), 0) << err();
  const std::string j = out();
  ASSERT_EQ(j.front(), '{');
  ASSERT_EQ(j.substr(j.size() - 2), "}\n");
  for (const char* key : {"arm_rmse_deg", "finger_rmse_deg", "arm_velocity_rmse_dps",
                          "finger_velocity_rmse_dps", "hand_position_rmse_mm", "joints"}) {
    EXPECT_NE(j.find("\"" + std::string(key) + "\":"), std::string::npos) << key;
  }
  for (const char* joint : {"left_upper_arm", "left_forearm", "left_wrist", "right_upper_arm",
                            "right_forearm", "right_wrist", "right_index_proximal"}) {
    for (const char* key : {"rmse_deg", "offset_deg", "velocity_rmse_dps", "true_rms_speed_dps"})
      EXPECT_TRUE(std::isfinite(json_number_at(j, key, joint))) << joint << " " << key;
  }
  // The collarbone has no sensor and is not scored on its own.
  EXPECT_EQ(j.find("\"left_shoulder\":"), std::string::npos);
}

TEST_F(AccuracyCommand, ConstantOffsetOnOneJointScoresThatAngleThere) {
  const Eigen::Quaterniond offset(
      Eigen::AngleAxisd(6 * kDeg, Eigen::Vector3d(1, -2, 0.5).normalized()));
  Session s;
  s.edit = [&](mcap::FrameRecord& f) { offset_joint(f, "left_forearm", offset); };
  ASSERT_EQ(run(write_session("offset.mcap", s)), 0) << err();
  const std::string j = out();
  EXPECT_NEAR(json_number_at(j, "rmse_deg", "left_forearm"), 6, 1e-6) << j;
  EXPECT_NEAR(json_number_at(j, "offset_deg", "left_forearm"), 6, 1e-6);
  EXPECT_LT(json_number_at(j, "velocity_rmse_dps", "left_forearm"), 1e-6);
  for (const char* other : {"left_upper_arm", "left_wrist", "right_upper_arm", "right_forearm",
                            "right_wrist", "left_index_proximal", "right_thumb_distal"})
    EXPECT_LT(json_number_at(j, "rmse_deg", other), 1e-6) << other;
  EXPECT_NEAR(json_number_at(j, "arm_rmse_deg"), 1.0, 1e-6);  // 6° on one of six
  EXPECT_LT(json_number_at(j, "finger_rmse_deg"), 1e-6);
  // The forearm's turn moves the left hand, not the right one.
  EXPECT_GT(json_number_at(j, "left_wrist", "hand_position_rmse_mm"), 1);
  EXPECT_LT(json_number_at(j, "right_wrist", "hand_position_rmse_mm"), 1e-6);
}

TEST_F(AccuracyCommand, ScoresFromTheCalibrationsEndOrFrom) {
  // An error during the calibration only: not scored by default.
  const Eigen::Quaterniond offset(Eigen::AngleAxisd(10 * kDeg, Eigen::Vector3d::UnitX()));
  Session s;
  s.edit = [&](mcap::FrameRecord& f) {
    if (f.t_ns < kStart + static_cast<std::int64_t>(kCalibrationS * 1e9))
      offset_joint(f, "right_wrist", offset);
  };
  const std::string p = write_session("from.mcap", s);
  ASSERT_EQ(run(p), 0) << err();
  EXPECT_LT(json_number_at(out(), "rmse_deg", "right_wrist"), 1e-6) << out();
  EXPECT_EQ(json_number_at(out(), "frames"), 161);
  ASSERT_EQ(run(p, true, 0.0), 0) << err();
  EXPECT_EQ(json_number_at(out(), "frames"), 601);
  EXPECT_NEAR(json_number_at(out(), "from_s"), 0, 1e-12);
  const double rmse = json_number_at(out(), "rmse_deg", "right_wrist");
  EXPECT_NEAR(rmse, 10 * std::sqrt(440.0 / 601.0), 1e-6);  // 440 of 601 frames off by 10°
  ASSERT_EQ(run(p, true, 11.0), 0) << err();
  EXPECT_EQ(json_number_at(out(), "frames"), 51);
  // Past the end: nothing to score.
  EXPECT_EQ(run(p, true, 20.0), 2);
  EXPECT_NE(err().find("nothing to score"), std::string::npos) << err();
}

TEST_F(AccuracyCommand, WithoutCalibrationScoresFromTheStart) {
  Session s;
  s.calibration = false;
  ASSERT_EQ(run(write_session("nocal.mcap", s), false), 0) << err();
  EXPECT_NE(out().find("601 frame pairs from 0.000 s (no calibration"), std::string::npos) << out();
}

TEST_F(AccuracyCommand, DifferentTimestampsPairByNearestAndSaySo) {
  Session s;
  s.truth_shift_ns = 3'000'000;
  const std::string p = write_session("shift.mcap", s);
  ASSERT_EQ(run(p), 0) << err();
  EXPECT_EQ(json_number_at(out(), "paired_nearest"), json_number_at(out(), "frames"));
  EXPECT_NEAR(json_number_at(out(), "max_pair_gap_ms"), 3, 1e-9);
  ASSERT_EQ(run(p, false), 0) << err();
  EXPECT_NE(out().find("paired by nearest t_ns"), std::string::npos) << out();
}

TEST_F(AccuracyCommand, NonFiniteFramesAreCountedNotAveraged) {
  Session s;
  int k = 0;
  s.edit = [&](mcap::FrameRecord& f) {
    if (k++ % 10 == 0) f.joints.back().velocity[1] = std::numeric_limits<double>::quiet_NaN();
  };
  const std::string p = write_session("nan.mcap", s);
  ASSERT_EQ(run(p), 0) << err();
  // Every tenth frame: 17 of the 161 after the calibration, 61 of all 601.
  EXPECT_EQ(json_number_at(out(), "non_finite"), 17);
  EXPECT_EQ(json_number_at(out(), "frames"), 161 - 17);
  EXPECT_LT(json_number_at(out(), "finger_velocity_rmse_dps"), 1e-6);
  ASSERT_EQ(run(p, false, 0.0), 0);
  EXPECT_NE(out().find("61 non-finite"), std::string::npos) << out();
}

TEST_F(AccuracyCommand, TableForAPerson) {
  ASSERT_EQ(run(write_session("table.mcap", {}), false), 0) << err();
  const std::string t = out();
  for (const char* want :
       {"joint", "RMSE °", "offset °", "left_upper_arm *", "right_wrist", "arm mean (6 joints)",
        "finger mean (", "hand position RMSE", "relative to the chest"})
    EXPECT_NE(t.find(want), std::string::npos) << want << "\n" << t;
}

TEST_F(AccuracyCommand, NoGroundTruthIsExitCode2) {
  Session s;
  s.truth = false;
  EXPECT_EQ(run(write_session("notruth.mcap", s)), 2);
  EXPECT_NE(err().find("/ground_truth"), std::string::npos) << err();
  EXPECT_TRUE(out().empty());
}

TEST_F(AccuracyCommand, UnreadableFilesAreExitCode1) {
  EXPECT_EQ(run(path("missing.mcap")), 1);
  EXPECT_FALSE(err().empty());
  { std::ofstream(path("text.mcap")) << "not an mcap file at all\n"; }
  EXPECT_EQ(run(path("text.mcap")), 1);
  EXPECT_NE(err().find("not a readable MCAP file"), std::string::npos) << err();
  const std::string whole = write_session("whole.mcap", {});
  for (const double fraction : {0.0, 0.01, 0.5, 0.97}) {
    const std::string p = cut(whole, fraction, "cut.mcap");
    EXPECT_EQ(run(p), 1) << fraction;
    EXPECT_FALSE(err().empty()) << fraction;
  }
  EXPECT_NE(err().find("damaged recording"), std::string::npos) << err();
  EXPECT_NE(err().find("truncated"), std::string::npos) << err();
}

TEST_F(AccuracyCommand, ASimulatedSessionScoresPlausibly) {
  SimCommandOptions so;
  so.output = path("sim.mcap");
  so.seed = 101;
  so.duration_s = 20;
  std::ostringstream sim_out, sim_err;
  ASSERT_EQ(run_sim_command(so, sim_out, sim_err), 0) << sim_err.str();
  ASSERT_EQ(run(so.output), 0) << err();
  const std::string j = out();
  const double arm = json_number_at(j, "arm_rmse_deg");
  EXPECT_GT(arm, 0) << j;
  EXPECT_LT(arm, 20);
  for (const char* key : {"finger_rmse_deg", "arm_velocity_rmse_dps", "finger_velocity_rmse_dps"})
    EXPECT_TRUE(std::isfinite(json_number_at(j, key))) << key;
  for (const char* joint : {"left_upper_arm", "right_wrist", "left_index_proximal"}) {
    for (const char* key : {"rmse_deg", "offset_deg", "velocity_rmse_dps", "true_rms_speed_dps"})
      EXPECT_TRUE(std::isfinite(json_number_at(j, key, joint))) << joint << " " << key;
  }
  // Scored from the recorded calibration's end, every frame paired exactly.
  EXPECT_NEAR(json_number_at(j, "from_s"), kDefaultPlanS, 1e-9);
  EXPECT_EQ(json_number_at(j, "paired_nearest"), 0);
  // 20 s at 100 Hz, less the last output delay's (12 ms) frames.
  EXPECT_GE(json_number_at(j, "frames"), 1998);
}

}  // namespace
}  // namespace demtrack::daemon
