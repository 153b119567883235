// Fault injection on the simulated standard station (virtual clock, so
// every assertion is about stream time, never wall time): a device
// unplugged and re-plugged, one stalled, one sending garbage. The other
// devices must keep streaming, errors must be counted, and no NaN may
// reach a frame.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "daemon/station/sim_source.hpp"
#include "daemon/station/station.hpp"
#include "station_test_support.hpp"

namespace demtrack::daemon {
namespace {

constexpr std::int64_t kMs = 1'000'000;

class FaultSimDevices : public ::testing::Test {
 protected:
  void SetUp() override {
    DaemonConfig config = test::simulated_config(100, 7);
    config.simulation.auto_calibrate = false;  // faults, not accuracy: keep the run short
    std::string error;
    station_ = Station::create(config, test::virtual_options(), error);
    ASSERT_TRUE(station_) << error;
    station_->set_frame_observer([this](const fusion::Frame& f) {
      for (const auto& j : f.joints) {
        const double v[] = {j.pose.rot.norm(), j.pose.lin.norm(), j.twist.ang.norm(),
                            j.twist.lin.norm()};
        for (double x : v) {
          if (!std::isfinite(x)) ++non_finite_;
        }
      }
      ++frames_;
    });
    ASSERT_TRUE(station_->start(error)) << error;
    t0_ = station_->start_ns();
  }
  void TearDown() override {
    if (station_) station_->stop();
  }

  const PipelineDeviceStatus& device(const std::string& slot) {
    for (const auto& d : station_->pipeline().devices()) {
      if (d.slot == slot) return d;
    }
    ADD_FAILURE() << "no slot " << slot;
    return station_->pipeline().devices().front();
  }
  std::size_t index_of(const std::string& slot) {
    return station_->sim_source()->with_trainee([&](sim::SimulatedTrainee& t) {
      for (std::size_t i = 0; i < t.devices().size(); ++i) {
        if (t.devices()[i].slot == slot) return i;
      }
      return t.devices().size();
    });
  }
  void run_to(std::int64_t offset_ns) { station_->run_until(t0_ + offset_ns); }

  std::unique_ptr<Station> station_;
  std::int64_t t0_ = 0;
  std::uint64_t non_finite_ = 0;
  std::uint64_t frames_ = 0;
};

TEST_F(FaultSimDevices, UnpluggedGloveComesBackWithinASecondOthersKeepStreaming) {
  const std::size_t glove = index_of("right_glove");
  run_to(1000 * kMs);
  const auto glove_before = device("right_glove").packets;
  const auto imu_before = device("left_forearm").packets;
  ASSERT_GT(glove_before, 50U);

  station_->sim_source()->with_trainee([&](sim::SimulatedTrainee& t) {
    t.set_plugged(glove, false);
    return 0;
  });
  run_to(2000 * kMs);
  // Unplugged for 1 s: at most the packets already in flight arrived.
  EXPECT_LE(device("right_glove").packets, glove_before + 2);
  EXPECT_GT(device("left_forearm").packets, imu_before + 90);  // 100 Hz IMU kept going
  const auto glove_unplugged = device("right_glove").packets;

  station_->sim_source()->with_trainee([&](sim::SimulatedTrainee& t) {
    t.set_plugged(glove, true);
    return 0;
  });
  // Back within 1 s of stream time: find the first step with new packets.
  std::int64_t back_after = -1;
  for (std::int64_t dt = 10 * kMs; dt <= 1000 * kMs; dt += 10 * kMs) {
    run_to(2000 * kMs + dt);
    if (device("right_glove").packets > glove_unplugged) {
      back_after = dt;
      break;
    }
  }
  ASSERT_GE(back_after, 0) << "the glove did not come back within 1 s";
  EXPECT_LT(back_after, 1000 * kMs);
  run_to(3000 * kMs);
  // Streaming again at its rate (75 Hz): most of the packets of the last ~0.9 s.
  EXPECT_GT(device("right_glove").packets, glove_unplugged + 50);
  EXPECT_EQ(device("right_glove").errors.total(), 0U);
  EXPECT_EQ(non_finite_, 0U);
  EXPECT_GT(frames_, 290U);
}

TEST_F(FaultSimDevices, StalledImuIsShownAndOthersAreUnaffected) {
  const std::size_t imu = index_of("left_hand");
  run_to(1000 * kMs);
  station_->sim_source()->with_trainee([&](sim::SimulatedTrainee& t) {
    t.set_stalled(imu, true);
    return 0;
  });
  const auto stalled_before = device("left_hand").packets;
  const auto other_before = device("right_hand").packets;
  run_to(2500 * kMs);
  EXPECT_LE(device("left_hand").packets, stalled_before + 2);
  EXPECT_GT(device("right_hand").packets, other_before + 140);
  const StationStatus s = station_->status();
  bool seen = false;
  for (const auto& d : s.devices) {
    if (d.slot == "left_hand") {
      EXPECT_EQ(d.state, "stalled");
      seen = true;
    } else {
      EXPECT_NE(d.state, "stalled") << d.slot;
    }
  }
  EXPECT_TRUE(seen);
  EXPECT_EQ(non_finite_, 0U);
}

TEST_F(FaultSimDevices, GarbageIsCountedAndNeverReachesFrames) {
  const std::size_t imu = index_of("right_forearm");
  const std::size_t glove = index_of("left_glove");
  station_->sim_source()->with_trainee([&](sim::SimulatedTrainee& t) {
    t.set_garbage(imu, 0.3);
    t.set_garbage(glove, 0.3);
    return 0;
  });
  run_to(2000 * kMs);
  EXPECT_GT(device("right_forearm").errors.total(), 10U);
  // The 5DT report has no checksum: a bit flip inside a sensor value
  // decodes as a plausible value, so only framing damage is detectable
  // (seed 7 measured 9 of ~45 corrupted packets).
  EXPECT_GT(device("left_glove").errors.total(), 0U);
  EXPECT_FALSE(device("right_forearm").errors.last_message().empty());
  for (const char* clean : {"left_forearm", "right_hand", "right_glove", "left_upper_arm"}) {
    EXPECT_EQ(device(clean).errors.total(), 0U) << clean;
    EXPECT_GT(device(clean).packets, 140U) << clean;
  }
  // The corrupted devices still deliver their good packets.
  EXPECT_GT(device("right_forearm").samples, 50U);
  EXPECT_EQ(non_finite_, 0U);
  const StationStatus s = station_->status();
  for (const auto& d : s.devices) {
    if (d.slot == "right_forearm") {
      EXPECT_GT(d.decode_errors, 10U);
    }
  }
}

}  // namespace
}  // namespace demtrack::daemon
