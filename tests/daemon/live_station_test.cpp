// demtrackd's station with source = "live" on fake transports: slots
// searching with no device, hotplugged devices streaming frames, one
// device unplugged and replugged while the other keeps streaming,
// garbage counted as decode errors without a NaN in any frame, and the
// permission hint in the status; an Xsens MTi configured on open, or
// refusing the configuration.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <iterator>
#include <utility>

#include "daemon/station/station.hpp"
#include "live_test_support.hpp"

namespace demtrack::daemon {
namespace {

namespace fs = std::filesystem;
using test::Fakes;
using test::glove_spec;
using test::wait_for;
using test::xsens_spec;

constexpr const char* kConfig = R"(
[source]
kind = "live"

[[device]]
name = "right_glove"
profile = "5dt-ultra-14-right"

[[device]]
name = "right_hand_imu"
profile = "xsens-mti-usb"
serial = "03880001"
segment = "right_hand"

[fusion]
output_rate_hz = 100
)";

class LiveStation : public ::testing::Test {
 protected:
  void start(BackendFactory factory) {
    StationOptions o;
    o.config_outputs = false;
    o.config_recording = false;
    o.backend_factory = std::move(factory);
    std::string error;
    station_ = Station::create(test::config_from(kConfig), o, error);
    ASSERT_TRUE(station_) << error;
    station_->set_frame_observer([this](const fusion::Frame& f) {
      for (const auto& j : f.joints) {
        const double v[] = {j.pose.rot.norm(), j.pose.lin.norm(), j.twist.ang.norm(),
                            j.twist.lin.norm(), j.angular_velocity_world.norm()};
        for (double x : v) {
          if (!std::isfinite(x)) ++non_finite_;
        }
      }
      ++frames_;
    });
    ASSERT_TRUE(station_->start(error)) << error;
  }
  void TearDown() override {
    if (station_) station_->stop();
  }
  std::optional<DeviceStatus> device(const std::string& slot) const {
    for (const auto& d : station_->status().devices)
      if (d.slot == slot) return d;
    return std::nullopt;
  }
  bool state_is(const std::string& slot, const std::string& state) const {
    const auto d = device(slot);
    return d && d->state == state;
  }
  std::uint64_t packets(const std::string& slot) const {
    const auto d = device(slot);
    return d ? d->packets : 0;
  }

  Fakes fakes_;
  std::unique_ptr<Station> station_;
  std::atomic<std::uint64_t> frames_{0};
  std::atomic<std::uint64_t> non_finite_{0};
};

TEST_F(LiveStation, SearchesWithoutDevicesThenPicksThemUpOnHotplug) {
  start(fakes_.factory());
  EXPECT_EQ(station_->status().source, "live");
  ASSERT_TRUE(wait_for([&] {
    return state_is("right_glove", "searching") && state_is("right_hand_imu", "searching");
  }));
  // Nothing attached, but the daemon is up and keeps its output clock.
  const auto frames_before = frames_.load();
  ASSERT_TRUE(wait_for([&] { return frames_.load() > frames_before + 5; }));
  EXPECT_TRUE(device("right_glove")->device_id.empty());

  const std::string glove_id = fakes_.hid->add(glove_spec("G1"));
  const std::string imu_id = fakes_.usb->add(xsens_spec("03880001"));
  ASSERT_TRUE(wait_for([&] {
    return state_is("right_glove", "streaming") && state_is("right_hand_imu", "streaming") &&
           packets("right_glove") > 20 && packets("right_hand_imu") > 20;
  }));
  EXPECT_EQ(device("right_glove")->device_id, glove_id);
  EXPECT_EQ(device("right_hand_imu")->device_id, imu_id);
  EXPECT_EQ(device("right_glove")->decode_errors, 0u);
  EXPECT_EQ(device("right_hand_imu")->decode_errors, 0u);
  EXPECT_EQ(non_finite_.load(), 0u);
}

TEST_F(LiveStation, UnplugOneDeviceTheOtherKeepsStreamingReplugResumes) {
  const std::string glove_id = fakes_.hid->add(glove_spec("G1"));
  fakes_.usb->add(xsens_spec("03880001"));
  start(fakes_.factory());
  ASSERT_TRUE(wait_for([&] {
    return state_is("right_glove", "streaming") && state_is("right_hand_imu", "streaming");
  }));

  fakes_.hid->unplug(glove_id);
  // gone, then at once (hotplug) searching again for it.
  ASSERT_TRUE(wait_for([&] { return state_is("right_glove", "searching"); }));
  EXPECT_EQ(device("right_glove")->reason,
            "no 5DT Data Glove Ultra 14, right hand on HID found (`demtrack devices` lists what "
            "is attached)")
      << device("right_glove")->reason;
  // Detached: its later status comes from the slot, the tracker streams on.
  const auto imu_before = packets("right_hand_imu");
  const auto glove_before = packets("right_glove");
  ASSERT_TRUE(wait_for([&] { return packets("right_hand_imu") > imu_before + 20; }));
  EXPECT_TRUE(state_is("right_hand_imu", "streaming"));
  EXPECT_EQ(packets("right_glove"), glove_before);

  fakes_.hid->replug(glove_id);
  ASSERT_TRUE(wait_for([&] {
    return state_is("right_glove", "streaming") && packets("right_glove") > glove_before + 10;
  }));
  EXPECT_EQ(device("right_glove")->device_id, glove_id);
  EXPECT_EQ(non_finite_.load(), 0u);
}

// The slot's side of a hotplug storm (the transports' own storms are in
// tests/drivers/*_transport_cases.cpp): the glove unplugged and replugged
// again and again; every cycle the slot's status goes to "searching" and
// back to "streaming" under the same device id with new packets, the
// tracker streams throughout, and the station ends with the threads and
// fds it had before.
TEST_F(LiveStation, HotplugStormEveryCycleTheSlotStreamsAgainUnderTheSameId) {
  constexpr int kCycles = 20;  // each waits for status snapshots (10 a second)
  const std::string glove_id = fakes_.hid->add(glove_spec("G1"));
  fakes_.usb->add(xsens_spec("03880001"));
  start(fakes_.factory());
  ASSERT_TRUE(wait_for([&] {
    return state_is("right_glove", "streaming") && state_is("right_hand_imu", "streaming");
  }));
  const auto census = [] {
    return std::pair{std::distance(fs::directory_iterator("/proc/self/fd"), {}),
                     std::distance(fs::directory_iterator("/proc/self/task"), {})};
  };
  const auto before = census();
  for (int n = 0; n < kCycles; ++n) {
    fakes_.hid->unplug(glove_id);
    ASSERT_TRUE(wait_for([&] { return state_is("right_glove", "searching"); })) << "cycle " << n;
    const auto glove_before = packets("right_glove");
    fakes_.hid->replug(glove_id);
    ASSERT_TRUE(wait_for([&] {
      return state_is("right_glove", "streaming") && packets("right_glove") > glove_before;
    })) << "cycle "
        << n;
    EXPECT_EQ(device("right_glove")->device_id, glove_id) << "cycle " << n;
  }
  EXPECT_TRUE(state_is("right_hand_imu", "streaming"));
  EXPECT_EQ(census(), before) << "(fds, threads) before the storm and after it";
  EXPECT_EQ(non_finite_.load(), 0u);
}

TEST_F(LiveStation, GarbageIsCountedAsDecodeErrorsAndNoNaNReachesFrames) {
  auto spec = glove_spec("G1");
  const auto good = spec.payload;
  spec.payload = [good](std::uint64_t n) {
    if (n % 4 != 3) return good(n);
    // Every fourth report: truncated (the 5DT report is 64 bytes).
    std::vector<std::uint8_t> bad(17, 0xFF);
    return bad;
  };
  fakes_.hid->add(spec);
  auto imu = xsens_spec("03880001");
  const auto good_imu = imu.payload;
  imu.payload = [good_imu](std::uint64_t n) {
    auto b = good_imu(n);
    if (n % 5 == 4) b.back() ^= 0x5A;  // bad checksum
    return b;
  };
  fakes_.usb->add(imu);
  start(fakes_.factory());
  ASSERT_TRUE(wait_for([&] {
    const auto g = device("right_glove");
    const auto i = device("right_hand_imu");
    return g && i && g->packets > 40 && i->packets > 40 && g->decode_errors >= 5 &&
           i->decode_errors >= 5;
  }));
  const auto g = *device("right_glove");
  EXPECT_FALSE(g.last_error.empty());
  EXPECT_LT(g.decode_errors, g.packets);  // the good ones still decode
  EXPECT_TRUE(state_is("right_glove", "streaming"));
  EXPECT_FALSE(device("right_hand_imu")->last_error.empty());
  EXPECT_GT(frames_.load(), 0u);
  EXPECT_EQ(non_finite_.load(), 0u);
}

TEST_F(LiveStation, PermissionHintInTheStatus) {
  fakes_.hid->add(glove_spec("G1"));
  fakes_.usb->add(xsens_spec("03880001"));
  auto locked = std::make_shared<test::LockedBackend>(fakes_.hid);
  test::LogCapture log;
  start([&](Transport t) -> std::shared_ptr<drivers::DeviceBackend> {
    if (t == Transport::hid) return locked;
    return fakes_.usb;
  });
  ASSERT_TRUE(wait_for([&] {
    const auto d = device("right_glove");
    return d && d->reason.find("no permission") != std::string::npos;
  }));
  const auto d = *device("right_glove");
  EXPECT_EQ(d.state, "searching");
  EXPECT_NE(d.reason.find("/dev/hidraw-G1"), std::string::npos) << d.reason;
  EXPECT_NE(d.reason.find("sudo usermod -aG demtrack $USER"), std::string::npos) << d.reason;
  ASSERT_TRUE(wait_for([&] { return locked->attempts.load() >= 3; }));
  EXPECT_EQ(log.count(spdlog::level::err, "no permission to open /dev/hidraw-G1"), 1u);
  // Logged once in all: the station does not repeat it as a warning.
  EXPECT_EQ(log.count(spdlog::level::warn, "no permission"), 0u);
  ASSERT_TRUE(wait_for([&] { return state_is("right_hand_imu", "streaming"); }));
}

// An MTi that powered up streaming another configuration: configured by
// the live source, then decoded without a single error (no MTData2 of the
// old layout reaches the decoder).
TEST_F(LiveStation, XsensInAnotherConfigurationIsConfiguredThenDecodesCleanly) {
  xbus::OutputConfiguration other;
  xbus::OutputItem q;
  q.type = xbus::DataType::quaternion;
  q.rate_hz = 400;
  other.items.push_back(q);
  auto mti = std::make_shared<test::FakeMti>(other, /*measuring=*/true);
  fakes_.usb->add(xsens_spec("03880001", std::chrono::milliseconds(5), mti));
  start(fakes_.factory());
  ASSERT_TRUE(wait_for(
      [&] { return state_is("right_hand_imu", "streaming") && packets("right_hand_imu") > 20; }));
  const auto d = *device("right_hand_imu");
  EXPECT_EQ(d.decode_errors, 0u) << d.last_error;
  EXPECT_EQ(d.reason, "xbus setup: measuring, 8 outputs configured");
}

// An MTi that refuses the configuration: its slot says why and stays
// unused, the daemon runs on.
TEST_F(LiveStation, XsensRefusingTheSetupShowsSetupFailedWithTheReason) {
  auto mti = std::make_shared<test::FakeMti>(xbus::OutputConfiguration{}, /*measuring=*/false);
  mti->before_answer = [](const xbus::Message& m, xbus::DeviceResponder& r) {
    if (m.mid == xbus::mid::kSetOutputConfiguration)
      r.fail_next(m.mid, xbus::error_code::kInvalidParameter);
  };
  fakes_.usb->add(xsens_spec("03880001", std::chrono::milliseconds(5), mti));
  start(fakes_.factory());
  ASSERT_TRUE(wait_for([&] { return state_is("right_hand_imu", "setup_failed"); }));
  const auto d = *device("right_hand_imu");
  EXPECT_EQ(d.reason,
            "xbus setup: device error 0x21 (invalid parameter) in reply to "
            "SetOutputConfiguration (0xc0)");
  EXPECT_EQ(d.packets, 0u);
  const auto frames_before = frames_.load();
  ASSERT_TRUE(wait_for([&] { return frames_.load() > frames_before + 5; }));
  EXPECT_TRUE(state_is("right_hand_imu", "setup_failed"));
}

}  // namespace
}  // namespace demtrack::daemon
