// After a calibration plan the status names, per IMU, whether it is
// calibrated and the multi-pose mounting solve's residual (its quality
// figure), for the page and `demtrack status --json`; nothing while the
// plan runs; the JSON keeps them, a missing residual as null.
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "daemon/station/station.hpp"
#include "daemon/status/status_json.hpp"
#include "tests/daemon/station_test_support.hpp"

namespace demtrack::daemon {
namespace {

StationStatus run_plan(const fusion::CalibrationPlan& plan, double seconds,
                       bool* empty_while_running) {
  DaemonConfig config = test::simulated_config(100);
  config.simulation.trainee.calibration = plan;
  std::string error;
  auto station = Station::create(config, test::virtual_options(), error);
  EXPECT_TRUE(station) << error;
  if (!station || !station->start(error)) return {};
  const std::int64_t t0 = station->start_ns();
  station->run_until(t0 + 2'000'000'000);
  const StationStatus during = station->status();
  *empty_while_running =
      during.calibration.state == "running" && during.calibration.segments.empty();
  station->run_until(t0 + static_cast<std::int64_t>(seconds * 1e9));
  StationStatus s = station->status();
  station->stop();
  return s;
}

TEST(CalibrationResultsStatus, TwoPosePlanGivesEveryImuItsResultAndResidual) {
  bool empty_while_running = false;
  const StationStatus s =
      run_plan(fusion::CalibrationPlan::standard(false, true), 14.0, &empty_while_running);
  EXPECT_TRUE(empty_while_running);
  ASSERT_EQ(s.calibration.state, "done");
  ASSERT_EQ(s.calibration.segments.size(), 7u);  // the standard station's IMUs
  std::set<std::string> segments;
  for (const CalibrationSegmentStatus& g : s.calibration.segments) {
    segments.insert(g.segment);
    EXPECT_FALSE(g.slot.empty());
    EXPECT_TRUE(g.calibrated) << g.slot;
    if (g.segment == "chest") {
      // The chest points the same way in both poses: nothing to solve
      // from, and the status says so.
      EXPECT_TRUE(std::isnan(g.residual_deg)) << g.residual_deg;
      EXPECT_NE(g.note.find("parallel"), std::string::npos) << g.note;
      continue;
    }
    // The arms' simulated mountings are rigid: what one rotation cannot
    // explain is noise, a few degrees at most.
    EXPECT_TRUE(std::isfinite(g.residual_deg)) << g.slot << ": " << g.note;
    EXPECT_GE(g.residual_deg, 0.0) << g.slot;
    EXPECT_LT(g.residual_deg, 5.0) << g.slot;
  }
  EXPECT_TRUE(segments.count("left_forearm") == 1 && segments.count("chest") == 1);

  // The JSON carries them as they are.
  std::string error;
  const auto back = parse_status_json(to_json(s), error);
  ASSERT_TRUE(back) << error;
  ASSERT_EQ(back->calibration.segments.size(), 7u);
  for (std::size_t i = 0; i < 7; ++i) {
    const CalibrationSegmentStatus& a = s.calibration.segments[i];
    const CalibrationSegmentStatus& b = back->calibration.segments[i];
    EXPECT_EQ(b.slot, a.slot);
    EXPECT_EQ(b.segment, a.segment);
    EXPECT_EQ(b.calibrated, a.calibrated);
    EXPECT_EQ(b.note, a.note);
    if (std::isfinite(a.residual_deg)) {
      EXPECT_DOUBLE_EQ(b.residual_deg, a.residual_deg);
    } else {
      EXPECT_TRUE(std::isnan(b.residual_deg));
    }
  }
}

TEST(CalibrationResultsStatus, OnePosePlanSaysWhyThereIsNoResidual) {
  bool empty_while_running = false;
  const StationStatus s = run_plan(fusion::CalibrationPlan::standard(), 10.0, &empty_while_running);
  ASSERT_EQ(s.calibration.state, "done");
  ASSERT_EQ(s.calibration.segments.size(), 7u);
  for (const CalibrationSegmentStatus& g : s.calibration.segments) {
    EXPECT_TRUE(g.calibrated) << g.slot;
    EXPECT_TRUE(std::isnan(g.residual_deg)) << g.slot;
    EXPECT_FALSE(g.note.empty()) << g.slot;
  }
  std::string error;
  const std::string json = to_json(s);
  EXPECT_NE(json.find(R"("residual_deg":null)"), std::string::npos) << json;
  const auto back = parse_status_json(json, error);
  ASSERT_TRUE(back) << error;
  EXPECT_TRUE(std::isnan(back->calibration.segments[0].residual_deg));
}

}  // namespace
}  // namespace demtrack::daemon
