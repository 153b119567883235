// Accuracy where users are: `demtrack sim` at the shipped defaults (the
// daemon's station and calibration plan, every fusion setting as shipped)
// scored by `demtrack accuracy --json`, on each real motion-capture clip
// beside the project (shared/data/mocap) and on scripted sessions of
// several seeds. The bounds are the figures these runs give today with a
// margin for a change that is not a regression (about a fifth), so a
// worse default fails here; bench/README.md has the figures of
// bench/mocap/run-mocap.
#include <gtest/gtest.h>

#include <filesystem>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "daemon/cli/accuracy_command.hpp"
#include "daemon/cli/sim_command.hpp"
#include "tests/daemon/replay_commands_fixture.hpp"
#include "tests/source_root.hpp"

namespace demtrack::daemon {
namespace {

namespace fs = std::filesystem;

struct Bounds {
  double arm_deg, worst_offset_deg, finger_deg;
  double arm_velocity_fraction, finger_velocity_fraction;  ///< of the true RMS speed
};

struct Scores {
  double arm_deg = 0, worst_offset_deg = 0, finger_deg = 0;
  double arm_velocity_fraction = 0, finger_velocity_fraction = 0;
};

struct DefaultAccuracy : test::RecordingFiles {
  // sim at the defaults, then accuracy --json on the recording.
  Scores score(const SimCommandOptions& o) const {
    std::ostringstream out, err;
    EXPECT_EQ(run_sim_command(o, out, err), 0) << err.str();
    AccuracyOptions a;
    a.input = o.output;
    a.json = true;
    std::ostringstream report, diagnostics;
    EXPECT_EQ(run_accuracy(a, report, diagnostics), 0) << diagnostics.str();
    const auto j = nlohmann::json::parse(report.str());
    Scores s;
    s.arm_deg = j.at("arm_rmse_deg").get<double>();
    s.finger_deg = j.at("finger_rmse_deg").get<double>();
    double arm_true = 0, finger_true = 0;
    int arms = 0, fingers = 0;
    for (const auto& [name, v] : j.at("joints").items()) {
      const bool arm =
          name.ends_with("upper_arm") || name.ends_with("forearm") || name.ends_with("_wrist");
      if (arm) {
        s.worst_offset_deg = std::max(s.worst_offset_deg, v.at("offset_deg").get<double>());
        arm_true += v.at("true_rms_speed_dps").get<double>();
        ++arms;
      } else if (v.at("moving").get<bool>()) {
        finger_true += v.at("true_rms_speed_dps").get<double>();
        ++fingers;
      }
    }
    EXPECT_EQ(arms, 6);
    EXPECT_GT(fingers, 0);
    s.arm_velocity_fraction = j.at("arm_velocity_rmse_dps").get<double>() / (arm_true / arms);
    s.finger_velocity_fraction =
        j.at("finger_velocity_rmse_dps").get<double>() / (finger_true / fingers);
    return s;
  }

  static void expect_within(const Scores& s, const Bounds& b, const std::string& what) {
    std::cout << what << ": arm " << s.arm_deg << "°, largest offset " << s.worst_offset_deg
              << "°, fingers " << s.finger_deg << "°, arm ω " << s.arm_velocity_fraction
              << " and finger ω " << s.finger_velocity_fraction << " of the true speed\n";
    EXPECT_LE(s.arm_deg, b.arm_deg) << what << ": arm RMSE (deg)";
    EXPECT_LE(s.worst_offset_deg, b.worst_offset_deg) << what << ": largest arm offset (deg)";
    EXPECT_LE(s.finger_deg, b.finger_deg) << what << ": finger RMSE (deg)";
    EXPECT_LE(s.arm_velocity_fraction, b.arm_velocity_fraction)
        << what << ": arm angular-velocity RMSE / true RMS speed";
    EXPECT_LE(s.finger_velocity_fraction, b.finger_velocity_fraction)
        << what << ": finger angular-velocity RMSE / true RMS speed";
  }
};

fs::path mocap_dir() { return fs::path(demtrack::test::shared_dir()) / "data" / "mocap"; }

TEST_F(DefaultAccuracy, EveryDevClip) {
  // Per clip: what it gives today, with the margin.
  const std::map<std::string, Bounds> bounds = {
      {"bandai-1_bye_normal_001", {0.6, 0.85, 2.65, 0.016, 0.235}},
      {"bandai-1_byebye_active_001", {1.35, 1.3, 2.25, 0.046, 0.255}},
      {"bandai-1_call_normal_001", {0.65, 0.85, 2.4, 0.022, 0.245}},
      {"bandai-1_guide_normal_001", {0.55, 0.65, 2.75, 0.015, 0.275}},
      {"bandai-1_punch_normal_001", {1.25, 1.5, 2.25, 0.04, 0.255}},
      {"bandai-1_respond_normal_001", {0.65, 0.75, 2.7, 0.017, 0.225}},
      {"cmu_131_01", {1.35, 0.95, 2.2, 0.038, 0.255}},
  };
  std::size_t seen = 0;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(mocap_dir(), ec)) {
    if (e.path().extension() != ".bvh") continue;
    const std::string name = e.path().stem().string();
    const auto b = bounds.find(name);
    if (b == bounds.end()) continue;  // a clip added later: bench/mocap/run-mocap measures it
    SimCommandOptions o;
    o.output = path(name + ".mcap");
    o.motion = e.path().string();
    expect_within(score(o), b->second, name);
    ++seen;
  }
  if (seen == 0)
    GTEST_SKIP() << "no dev clips in " << mocap_dir() << " (shared/ beside the project)";
  EXPECT_EQ(seen, bounds.size()) << "a dev clip is missing from " << mocap_dir();
}

TEST_F(DefaultAccuracy, ScriptedSessionsOfSeveralSeeds) {
  const std::map<std::uint64_t, Bounds> bounds = {
      {101, {0.6, 0.6, 2.25, 0.032, 0.21}},
      {202, {0.7, 0.9, 2.05, 0.024, 0.305}},
      {303, {0.8, 0.7, 1.9, 0.035, 0.265}},
  };
  for (const auto& [seed, b] : bounds) {
    SimCommandOptions o;
    o.output = path("seed" + std::to_string(seed) + ".mcap");
    o.seed = seed;
    o.duration_s = 20;
    expect_within(score(o), b, "seed " + std::to_string(seed));
  }
}

}  // namespace
}  // namespace demtrack::daemon
