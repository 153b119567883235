// End to end: the station on the simulated standard station (virtual
// clock, auto-calibration at start) → the VMC sink → a VMC receiver on a
// loopback port in this test. Bone names and counts must be exactly the
// Performer set every frame; rotations must match the simulator's ground
// truth after calibration.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <string>
#include <vector>

#include "daemon/outputs/vmc/vmc_bones.hpp"
#include "daemon/outputs/vmc/vmc_coordinates.hpp"
#include "daemon/station/sim_source.hpp"
#include "daemon/station/station.hpp"
#include "station_test_support.hpp"
#include "tests/daemon/liblo_osc_reader.hpp"

namespace demtrack::daemon {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

struct VmcFrame {
  double time_s = -1;
  int calibration_state = -1;                       ///< /VMC/Ext/OK's second argument
  std::map<std::string, Eigen::Quaterniond> bones;  // Unity localRotation
  std::vector<std::string> order;
};

std::vector<VmcFrame> parse(const std::vector<std::vector<std::uint8_t>>& datagrams,
                            std::string& error) {
  std::vector<VmcFrame> frames(1);
  for (const auto& d : datagrams) {
    const auto r = test::liblo_read(d);
    if (!r.packet) {
      error = r.error;
      return {};
    }
    for (const auto& m : r.packet->messages) {
      if (m.address == "/VMC/Ext/Bone/Pos") {
        const auto& name = std::get<std::string>(m.args.at(0));
        auto f = [&](std::size_t i) { return static_cast<double>(std::get<float>(m.args.at(i))); };
        frames.back().bones[name] = Eigen::Quaterniond(f(7), f(4), f(5), f(6));
        frames.back().order.push_back(name);
      } else if (m.address == "/VMC/Ext/OK" && m.args.size() >= 2) {
        frames.back().calibration_state = std::get<std::int32_t>(m.args.at(1));
      } else if (m.address == "/VMC/Ext/T") {
        frames.back().time_s = static_cast<double>(std::get<float>(m.args.at(0)));
        frames.emplace_back();
      }
    }
  }
  frames.pop_back();  // the open one after the last /VMC/Ext/T
  return frames;
}

// The true local rotation of a VMC bone: our locals from the bone's
// parent joint (exclusive) down to its joint (inclusive).
Eigen::Quaterniond truth_bone(const sim::TruthFrame& truth, const skel::Skeleton& s,
                              const vmc::BoneMapping& b) {
  Eigen::Quaterniond q = truth.joints[b.joint].local;
  for (skel::JointIndex j = s.info(b.joint).parent; j != b.parent; j = s.info(j).parent) {
    q = truth.joints[j].local * q;
  }
  return q.normalized();
}

bool chain_tracked(const fusion::Frame& f, const skel::Skeleton& s, const vmc::BoneMapping& b) {
  for (skel::JointIndex j = b.joint; j != b.parent; j = s.info(j).parent) {
    if (!f.joints[j].flags.orientation_tracked) return false;
  }
  return true;
}

TEST(E2eVmc, PerformerBonesMatchGroundTruthAfterCalibration) {
  test::UdpReceiver receiver;
  DaemonConfig config = test::simulated_config(100);
  VmcOptions vo;
  vo.port = receiver.port();
  vo.rate_hz = 50;
  config.vmc.push_back(vo);

  std::string error;
  auto station = Station::create(config, test::virtual_options(), error);
  ASSERT_TRUE(station) << error;
  auto capture = std::make_unique<test::CaptureSink>();
  test::CaptureSink* frames_sink = capture.get();
  station->add_sink(std::move(capture));
  ASSERT_TRUE(station->start(error)) << error;
  const std::int64_t t0 = station->start_ns();
  const std::int64_t end = t0 + 14'000'000'000;  // calibration 8.8 s, then 5 s of session
  station->run_until(end);
  station->flush_outputs();
  const auto datagrams = receiver.drain();
  const auto frames = frames_sink->frames();
  station->stop();

  ASSERT_FALSE(frames.empty());
  const auto vmc_frames = parse(datagrams, error);
  ASSERT_TRUE(error.empty()) << error;
  // 100 Hz frames decimated to 50 Hz over 14 s: 700 VMC frames (±1 for
  // the clock's first tick and the silent-latency tail).
  EXPECT_NEAR(static_cast<double>(vmc_frames.size()), 700.0, 2.0);

  // /VMC/Ext/OK follows the plan: calibrating (2) while it runs,
  // calibrated (3) once it is done.
  for (const VmcFrame& f : vmc_frames) {
    if (f.time_s > 0.5 && f.time_s < 8.0) {
      ASSERT_EQ(f.calibration_state, 2) << "at T=" << f.time_s;
    }
    if (f.time_s > 10.0) {
      ASSERT_EQ(f.calibration_state, 3) << "at T=" << f.time_s;
    }
  }

  const auto bones = vmc::performer_bones();
  ASSERT_EQ(bones.size(), 41U);
  for (const VmcFrame& f : vmc_frames) {
    ASSERT_EQ(f.order.size(), bones.size()) << "at T=" << f.time_s;
    for (std::size_t i = 0; i < bones.size(); ++i) {
      ASSERT_EQ(f.order[i], bones[i].unity_name) << "at T=" << f.time_s;
    }
  }

  // Rotations after the calibration (plan 8.8 s, 1 s to settle).
  const skel::Skeleton& skeleton = station->skeleton();
  std::map<std::int64_t, const fusion::Frame*> by_time;
  for (const auto& f : frames) by_time[f.t_ns] = &f;
  const std::int64_t first_t = frames.front().t_ns;
  std::vector<double> arm_errors, finger_errors;
  for (const VmcFrame& vf : vmc_frames) {
    const std::int64_t t =
        first_t + static_cast<std::int64_t>(std::llround(vf.time_s * 100.0)) * 10'000'000;
    if (t < t0 + 10'000'000'000) continue;
    auto it = by_time.find(t);
    ASSERT_NE(it, by_time.end()) << "no frame at " << t;
    const sim::TruthFrame truth =
        station->sim_source()->with_trainee([&](sim::SimulatedTrainee& tr) { return tr.truth(t); });
    for (const auto& b : bones) {
      if (b.parent == skel::kNoParent || !chain_tracked(*it->second, skeleton, b)) continue;
      const Eigen::Quaterniond expected = vmc::to_unity(truth_bone(truth, skeleton, b));
      const double err = test::angle_between(expected, vf.bones.at(std::string(b.unity_name)));
      const bool finger = skeleton.info(b.joint).name.find("_hand") == std::string_view::npos &&
                          b.unity_name.find("Hand") == std::string_view::npos &&
                          b.unity_name.find("Arm") == std::string_view::npos &&
                          b.unity_name.find("Shoulder") == std::string_view::npos;
      (finger ? finger_errors : arm_errors).push_back(err);
    }
  }
  ASSERT_GT(arm_errors.size(), 100U);
  ASSERT_GT(finger_errors.size(), 100U);
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  };
  auto p95 = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() * 95 / 100];
  };
  RecordProperty("arm_median_deg", std::to_string(median(arm_errors) / kDeg));
  RecordProperty("finger_median_deg", std::to_string(median(finger_errors) / kDeg));
  std::printf(
      "arm bones: median %.2f deg, p95 %.2f deg (%zu); fingers: median %.2f, p95 %.2f (%zu)\n",
      median(arm_errors) / kDeg, p95(arm_errors) / kDeg, arm_errors.size(),
      median(finger_errors) / kDeg, p95(finger_errors) / kDeg, finger_errors.size());
  // Seed 1 measured: arms median 10.7°, p95 21.9° (IMU noise, 0.2 rad
  // mounting errors only partly removed by the static calibration, the
  // clavicle estimated from the upper arm); fingers median 0.7°, p95 5.2°
  // (glove curves calibrated on the four hand poses). The bounds leave
  // ~40 % headroom for other seeds and still catch every wiring mistake
  // (a swapped axis, side or bone is ≥ 30° off, a stale stream grows
  // without bound).
  EXPECT_LT(median(arm_errors), 15 * kDeg);
  EXPECT_LT(p95(arm_errors), 30 * kDeg);
  EXPECT_LT(median(finger_errors), 3 * kDeg);
  EXPECT_LT(p95(finger_errors), 10 * kDeg);
}

}  // namespace
}  // namespace demtrack::daemon
