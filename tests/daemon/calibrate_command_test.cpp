// `demtrack calibrate`: the prompt's rendering (headings, countdown,
// results, message attribution) without a terminal, and the command on
// the simulated standard station on the station's virtual clock — the
// trainee performs the plan, the written file names every IMU and both
// gloves with unit quaternions close to the simulator's true mounting; a
// missing device fails the step, exits 2 and writes nothing.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <set>
#include <sstream>
#include <string>

#include "daemon/cli/calibrate_command.hpp"
#include "daemon/cli/calibration_prompt.hpp"
#include "daemon/cli/run_command.hpp"
#include "daemon/config/config_loader.hpp"
#include "daemon/station/sim_source.hpp"
#include "daemon/station/station.hpp"
#include "devices/pipeline/calibration_file.hpp"
#include "sim/trainee/simulated_trainee.hpp"
#include "station_test_support.hpp"

namespace demtrack::daemon {
namespace {

namespace fs = std::filesystem;
constexpr double kDeg = std::numbers::pi / 180.0;

// ---------------------------------------------------------------- prompt

TEST(CalibrationPromptText, HeadingNamesStepDurationAndInstruction) {
  const auto plan = fusion::CalibrationPlan::standard();
  EXPECT_EQ(step_heading(plan, 0), "Step 1/5, 4.0 s: " + plan.steps[0].instruction);
  EXPECT_EQ(step_heading(plan, 3), "Step 4/5, 1.2 s: " + plan.steps[3].instruction);
  EXPECT_EQ(step_heading(plan, 5), "Calibration finished.");
  const auto functional = fusion::CalibrationPlan::standard(true);
  EXPECT_EQ(step_heading(functional, 5).rfind("Step 6/6, 4.0 s: Keeping your upper arms", 0), 0U);
}

TEST(CalibrationPromptText, CountdownBarAndSecondsLeft) {
  EXPECT_EQ(countdown_line(4.0, 0.0), "  [....................] hold 4.0 s");
  EXPECT_EQ(countdown_line(4.0, 0.5), "  [##########..........] hold 2.0 s");
  EXPECT_EQ(countdown_line(1.2, 1.0), "  [####################] hold 0.0 s");
  // Out of range and non-finite progress never break the line.
  EXPECT_EQ(countdown_line(1.2, 7.0), countdown_line(1.2, 1.0));
  EXPECT_EQ(countdown_line(1.2, -3.0), countdown_line(1.2, 0.0));
  EXPECT_EQ(countdown_line(1.2, std::nan("")), countdown_line(1.2, 0.0));
  EXPECT_EQ(lead_in_line(2.2), "Calibration starts in 3 s: get ready.");
  EXPECT_EQ(lead_in_line(-1), "Calibration starts in 0 s: get ready.");
  EXPECT_EQ(step_result_line({}), "  ok");
  EXPECT_EQ(step_result_line({"a", "b"}), "  problem: a; b");
}

TEST(CalibrationPromptText, PlainOutputHasOneHeadingAndOneResultPerStep) {
  const auto plan = fusion::CalibrationPlan::standard();
  std::ostringstream out;
  CalibrationPrompt prompt(plan, out, false);
  prompt.lead_in(2.5);
  prompt.lead_in(2.4);  // same whole second: no second line
  prompt.lead_in(0.5);
  std::vector<std::string> messages;
  prompt.update(0, 0.1, messages);
  prompt.update(0, 0.9, messages);
  messages.push_back("N-pose: imu right_forearm: no data");
  prompt.update(1, 0.0, messages);  // step 0 ended with a message
  prompt.update(4, 0.5, messages);  // steps 1..3 ended without new ones
  messages.push_back("glove left: no samples during 'spread'");
  prompt.update(5, 1.0, messages);

  std::ostringstream want;
  want << "Calibration starts in 3 s: get ready.\nCalibration starts in 1 s: get ready.\n";
  want << step_heading(plan, 0) << "\n  problem: N-pose: imu right_forearm: no data\n";
  for (std::size_t i = 1; i < 4; ++i) want << step_heading(plan, i) << "\n  ok\n";
  want << step_heading(plan, 4) << "\n  problem: glove left: no samples during 'spread'\n";
  EXPECT_EQ(out.str(), want.str());
  ASSERT_EQ(prompt.step_messages().size(), 5U);
  EXPECT_EQ(prompt.step_messages()[0].size(), 1U);
  EXPECT_TRUE(prompt.step_messages()[2].empty());
  EXPECT_EQ(prompt.step_messages()[4].size(), 1U);
}

TEST(CalibrationPromptText, TerminalRedrawsTheCountdownInPlace) {
  const auto plan = fusion::CalibrationPlan::standard();
  std::ostringstream out;
  CalibrationPrompt prompt(plan, out, true);
  prompt.update(0, 0.25, {});
  prompt.update(0, 0.5, {});
  prompt.update(1, 0.0, {});
  const std::string s = out.str();
  const std::string want = step_heading(plan, 0) + "\n\r" + countdown_line(4.0, 0.25) + "\r" +
                           countdown_line(4.0, 0.5) + "\r" + countdown_line(4.0, 1.0) + "\n  ok\n" +
                           step_heading(plan, 1) + "\n\r" + countdown_line(1.2, 0.0);
  EXPECT_EQ(s, want);
}

// ---------------------------------------------------------------- command

class CalibrateCommand : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("demtrack-calibrate-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    config_ = (dir_ / "station.toml").string();
    std::ofstream(config_) << "[source]\nkind = \"simulated\"\n\n[simulation]\nseed = 5\n\n"
                              "[user]\nname = \"trainee-5\"\ncalibration = \"trainee.cal.toml\"\n\n"
                              "[user.body]\nheight = 1.75\n\n[fusion]\noutput_rate_hz = 100\n";
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string cal_path() const { return (dir_ / "trainee.cal.toml").string(); }

  CalibrateCommandOptions options() const {
    CalibrateCommandOptions o;
    o.config_file = config_;
    o.virtual_clock = true;
    o.log_level = "off";
    return o;
  }
  double calibrate_to_true_mounting(const std::string& plan_name, bool functional,
                                    double bound_deg);

  fs::path dir_;
  std::string config_;
};

// Runs `demtrack calibrate --plan <plan_name> [--functional]` on the
// simulated trainee and checks the written file against the trainee's true
// mountings: every IMU within bound_deg; returns the worst error (rad).
double CalibrateCommand::calibrate_to_true_mounting(const std::string& plan_name, bool functional,
                                                    double bound_deg) {
  CalibrateCommandOptions o = options();
  o.plan = plan_name;
  o.functional = functional;
  std::ostringstream out, err;
  EXPECT_EQ(run_calibrate_command(o, out, err), kExitOk) << err.str() << out.str();
  const auto plan = *fusion::CalibrationPlan::named(plan_name + (functional ? "+functional" : ""));
  for (std::size_t i = 0; i < plan.steps.size(); ++i) {
    EXPECT_NE(out.str().find(step_heading(plan, i) + "\n  ok\n"), std::string::npos)
        << "step " << i << " in:\n"
        << out.str();
  }
  EXPECT_NE(out.str().find("wrote " + cal_path() + " (7 IMUs, gloves: left, right)"),
            std::string::npos)
      << out.str();

  const auto loaded = load_calibration(cal_path());
  EXPECT_TRUE(loaded.calibration) << (loaded.errors.empty() ? "" : loaded.errors[0].to_string());
  if (!loaded.calibration) return 10.0;
  const UserCalibration& c = *loaded.calibration;
  EXPECT_EQ(c.user, "trainee-5");
  EXPECT_TRUE(c.gloves[0].has_value());
  EXPECT_TRUE(c.gloves[1].has_value());

  // The truth: the same configuration's trainee (mountings come from the seed).
  const auto config = load_config(config_);
  EXPECT_TRUE(config.config);
  if (!config.config) return 10.0;
  const sim::SimulatedTrainee trainee(resolve_trainee(*config.config, 1));
  std::map<std::string, Eigen::Quaterniond> truth;  // slot → segment → sensor
  for (std::size_t i = 0; i < trainee.devices().size(); ++i) {
    if (auto mount = trainee.imu_mount(i)) {
      truth[trainee.devices()[i].slot] = mount->sensor_to_segment.conjugate();
    }
  }
  EXPECT_EQ(truth.size(), 7U);  // three per arm and the chest
  EXPECT_EQ(c.imus.size(), 7U);
  std::set<std::string> slots;
  double worst = 0;
  for (const UserCalibration::Imu& imu : c.imus) {
    slots.insert(imu.slot);
    EXPECT_TRUE(truth.count(imu.slot)) << imu.slot;
    if (!truth.count(imu.slot)) continue;
    EXPECT_TRUE(imu.calibration.calibrated) << imu.slot;
    const Eigen::Quaterniond& q = imu.calibration.segment_to_sensor;
    EXPECT_NEAR(q.norm(), 1.0, 1e-9) << imu.slot;
    const double err_rad = test::angle_between(q, truth[imu.slot]);
    worst = std::max(worst, err_rad);
    std::printf("%s: %-16s mounting error after calibration %.2f deg\n", plan.name.c_str(),
                imu.slot.c_str(), err_rad / kDeg);
    // Seed 5 measured (dev build): 0.3° … 8.3°, worst the hand IMUs — the
    // N-pose calibration inherits the orientation filter's error at that
    // instant (heading shared by the 9D IMUs, gyro bias not yet settled).
    // The nominal mounting alone is off by up to mount_error = 0.2 rad
    // (11.5°), a wrong axis or side by ≥ 30°: 12° separates them and
    // leaves room for filter changes.
    // The chest points the same way in the T- and the N-pose, so no plan
    // shows it gravity in a second direction: its mounting about the
    // vertical comes from its magnetometer's heading (1.8° for seed 5).
    const double bound = imu.slot == "chest" ? std::max(bound_deg, 2.5) : bound_deg;
    EXPECT_LT(err_rad, bound * kDeg) << plan.name << " " << imu.slot;
  }
  EXPECT_EQ(slots.size(), 7U);
  std::printf("%s: worst %.2f deg\n", plan.name.c_str(), worst / kDeg);
  return worst;
}

TEST_F(CalibrateCommand, SimulatedTraineeCalibratesToItsTrueMounting) {
  calibrate_to_true_mounting("standard", false, 12.0);
}

// The full plan (standing still, magnetometer rotations, T-pose, N-pose,
// hand poses, elbows): the T-pose fixes each arm IMU's mounting about the
// vertical, which the N-pose alone takes from the magnetometer heading;
// standing still first lets the gyro biases settle before the rotations.
// Seed 5 measured (release): 0.04° … 0.37° per IMU (before the still
// step 0.73° … 1.39°; standard: 0.29° … 8.30°); asserted at 1°. (Hard-iron
// fits that are not trusted are reported as notes, not failures.)
TEST_F(CalibrateCommand, FullPlanCalibratesCloserThanTheNPoseAlone) {
  const double standard = calibrate_to_true_mounting("standard", false, 12.0);
  const double full = calibrate_to_true_mounting("full", true, 1.0);
  EXPECT_LT(full, standard);
}

TEST_F(CalibrateCommand, UnknownPlanIsAConfigurationError) {
  CalibrateCommandOptions o = options();
  o.plan = "sideways";
  std::ostringstream out, err;
  EXPECT_EQ(run_calibrate_command(o, out, err), kExitConfigError);
  EXPECT_NE(err.str().find("--plan 'sideways': expected standard, two-pose or full"),
            std::string::npos)
      << err.str();
  EXPECT_FALSE(std::filesystem::exists(cal_path()));
}

TEST_F(CalibrateCommand, MissingDeviceFailsTheStepAndWritesNothing) {
  CalibrateCommandOptions o = options();
  o.output = (dir_ / "other.toml").string();
  o.plan = "standard";  // its first step needs every IMU
  o.prepare = [](Station& s) {
    s.sim_source()->with_trainee([](sim::SimulatedTrainee& t) {
      for (std::size_t i = 0; i < t.devices().size(); ++i) {
        if (t.devices()[i].slot == "right_forearm") t.set_plugged(i, false);
      }
    });
  };
  std::ostringstream out, err;
  EXPECT_EQ(run_calibrate_command(o, out, err), kExitRuntimeError);
  EXPECT_NE(err.str().find("right_forearm"), std::string::npos) << err.str();
  EXPECT_NE(err.str().find("no file written"), std::string::npos) << err.str();
  // The step that needed it says so, the glove steps went well.
  const auto plan = fusion::CalibrationPlan::standard();
  EXPECT_NE(out.str().find(step_heading(plan, 0) + "\n  problem: "), std::string::npos)
      << out.str();
  EXPECT_NE(out.str().find(step_heading(plan, 1) + "\n  ok\n"), std::string::npos) << out.str();
  EXPECT_FALSE(fs::exists(o.output));
  EXPECT_FALSE(fs::exists(cal_path()));
}

TEST_F(CalibrateCommand, NoOutputNamedIsAConfigurationError) {
  std::ofstream(config_) << "[source]\nkind = \"simulated\"\n";
  std::ostringstream out, err;
  EXPECT_EQ(run_calibrate_command(options(), out, err), kExitConfigError);
  EXPECT_NE(err.str().find("--output"), std::string::npos) << err.str();
}

}  // namespace
}  // namespace demtrack::daemon
