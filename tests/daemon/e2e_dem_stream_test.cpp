// End to end: the station on the simulated standard station (virtual
// clock, auto-calibration at start) → two native DEM stream outputs, one
// over loopback UDP (every frame, split into parts) and one over a Unix
// datagram socket (decimated to 50 Hz, one datagram per frame) → the
// client library's Receiver (client/demtrack_client.hpp) in this test.
// Every frame must arrive complete and bit-exact with what the fuser
// produced (a capture sink next to the outputs), stream sequence numbers
// without gaps, 61 joints in index order; after the calibration the local
// rotations must match the simulator's ground truth.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstring>
#include <filesystem>
#include <map>
#include <mutex>
#include <numbers>
#include <thread>
#include <vector>

#include "client/demtrack_client.hpp"
#include "daemon/outputs/dem_stream/dem_stream_sink.hpp"
#include "daemon/station/sim_source.hpp"
#include "daemon/station/station.hpp"
#include "fusion/dem.hpp"
#include "station_test_support.hpp"

namespace demtrack::daemon {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

/// Receives frames on its own thread.
class Collector {
 public:
  explicit Collector(std::unique_ptr<client::Receiver> r) : receiver_(std::move(r)) {
    thread_ = std::thread([this] {
      client::Frame f;
      while (!stop_.load()) {
        if (!receiver_->next(f, 20)) continue;
        std::lock_guard lock(mutex_);
        frames_.push_back(f);
      }
    });
  }
  ~Collector() { stop(); }
  void stop() {
    stop_.store(true);
    if (thread_.joinable()) thread_.join();
  }
  std::size_t count() {
    std::lock_guard lock(mutex_);
    return frames_.size();
  }
  /// Waits until `n` frames arrived (or 5 s passed); true when they did.
  bool wait_for(std::size_t n) {
    for (int i = 0; i < 500 && count() < n; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return count() >= n;
  }
  const std::vector<client::Frame>& frames() const { return frames_; }  // after stop()
  const client::Stats& stats() const { return receiver_->stats(); }     // after stop()

 private:
  std::unique_ptr<client::Receiver> receiver_;
  std::atomic<bool> stop_{false};
  std::mutex mutex_;
  std::vector<client::Frame> frames_;
  std::thread thread_;
};

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

/// Bit-exact: the record says what the fuser's frame says.
void expect_same(const fusion::Frame& sent, const client::Frame& got) {
  ASSERT_EQ(got.joints.size(), client::kJointCount);
  EXPECT_EQ(got.t_ns, sent.t_ns);
  EXPECT_EQ(got.frame_seq, sent.seq);
  for (std::size_t j = 0; j < client::kJointCount; ++j) {
    const fusion::JointState& s = sent.joints[j];
    const client::JointRecord& r = got.joints[j];
    ASSERT_EQ(r.index, j);
    ASSERT_EQ(r.flags, stream_flags(s.flags)) << "joint " << j << " at " << sent.t_ns;
    for (int k = 0; k < 3; ++k) {
      ASSERT_TRUE(same_bits(r.pose[k], s.pose.rot[k])) << j;
      ASSERT_TRUE(same_bits(r.pose[3 + k], s.pose.lin[k])) << j;
      ASSERT_TRUE(same_bits(r.twist[k], s.twist.ang[k])) << j;
    }
  }
}

TEST(E2eDemStream, FramesArriveCompleteInOrderAndMatchGroundTruth) {
  std::string error;
  auto udp = client::Receiver::udp("127.0.0.1", 0, error);
  ASSERT_TRUE(udp) << error;
  const std::string unix_path = (std::filesystem::temp_directory_path() /
                                 ("demtrack-e2e-dem-" + std::to_string(::getpid()) + ".sock"))
                                    .string();
  auto local = client::Receiver::unix_path(unix_path, error);
  ASSERT_TRUE(local) << error;

  DaemonConfig config = test::simulated_config(100);
  DemStreamOptions u;
  u.port = udp->port();
  config.dem_streams.push_back(u);
  DemStreamOptions x;
  x.unix_path = unix_path;
  x.rate_hz = 50;
  config.dem_streams.push_back(x);
  Collector udp_frames(std::move(udp));
  Collector unix_frames(std::move(local));

  auto station = Station::create(config, test::virtual_options(), error);
  ASSERT_TRUE(station) << error;
  auto capture = std::make_unique<test::CaptureSink>();
  test::CaptureSink* captured = capture.get();
  station->add_sink(std::move(capture));
  ASSERT_TRUE(station->start(error)) << error;
  const std::int64_t t0 = station->start_ns();
  const std::int64_t end = t0 + 12'000'000'000;  // calibration 8.8 s, then 3 s of session
  // In steps, waiting for the receivers: the virtual clock outruns any
  // socket buffer, and this test is about the stream, not about drops.
  std::map<std::int64_t, sim::TruthFrame> truth;
  for (std::int64_t t = t0; t < end;) {
    t = std::min(end, t + 100'000'000);
    station->run_until(t);
    station->flush_outputs();
    const std::size_t n = captured->stats().frames;
    ASSERT_TRUE(udp_frames.wait_for(n)) << udp_frames.count() << " of " << n;
  }
  const auto frames = captured->frames();
  for (const auto& f : frames) {
    if (f.t_ns < t0 + 10'000'000'000) continue;
    truth[f.t_ns] = station->sim_source()->with_trainee(
        [&](sim::SimulatedTrainee& tr) { return tr.truth(f.t_ns); });
  }
  ASSERT_TRUE(unix_frames.wait_for(frames.size() / 2 - 1));
  station->stop();
  udp_frames.stop();
  unix_frames.stop();

  ASSERT_GT(frames.size(), 1100U);
  // UDP: every frame, complete, in order, nothing rejected.
  const auto& got = udp_frames.frames();
  ASSERT_EQ(got.size(), frames.size());
  const client::Stats& us = udp_frames.stats();
  EXPECT_EQ(us.lost_frames, 0U);
  EXPECT_EQ(us.incomplete_frames, 0U);
  EXPECT_EQ(us.bad_version + us.bad_magic + us.bad_length + us.bad_values + us.stale, 0U)
      << us.last_error;
  // Parts < 1400 bytes: (1399 − 48) / 208 = 6 records each, 61 joints → 11 parts.
  const std::size_t per_part =
      (client::kMaxUdpDatagram - 1 - client::kHeaderSize) / client::kRecordSize;
  EXPECT_EQ(us.datagrams, us.frames * ((client::kJointCount + per_part - 1) / per_part));
  for (std::size_t i = 0; i < got.size(); ++i) {
    if (i > 0) {
      ASSERT_EQ(got[i].stream_seq, got[i - 1].stream_seq + 1);
    }
    expect_same(frames[i], got[i]);
    if (::testing::Test::HasFatalFailure()) return;
  }

  // Unix socket: one datagram per frame, decimated to every second frame.
  const auto& half = unix_frames.frames();
  const client::Stats& xs = unix_frames.stats();
  EXPECT_EQ(xs.datagrams, xs.frames);
  EXPECT_EQ(xs.lost_frames, 0U);
  EXPECT_NEAR(static_cast<double>(half.size()), static_cast<double>(frames.size()) / 2, 1.0);
  std::map<std::uint64_t, const fusion::Frame*> by_seq;
  for (const auto& f : frames) by_seq[f.seq] = &f;
  for (std::size_t i = 0; i < half.size(); ++i) {
    if (i > 0) {
      ASSERT_EQ(half[i].stream_seq, half[i - 1].stream_seq + 1);
      ASSERT_EQ(half[i].frame_seq, half[i - 1].frame_seq + 2);
    }
    ASSERT_TRUE(by_seq.count(half[i].frame_seq));
    expect_same(*by_seq[half[i].frame_seq], half[i]);
    if (::testing::Test::HasFatalFailure()) return;
  }

  // Against the truth, after the calibration (plan 8.8 s, 1.2 s to settle):
  // each tracked joint's local rotation from the stream's DEM pose.
  const skel::Skeleton& skeleton = station->skeleton();
  std::vector<double> arm, finger;
  for (const client::Frame& f : got) {
    auto it = truth.find(f.t_ns);
    if (it == truth.end()) continue;
    for (const client::JointRecord& r : f.joints) {
      if ((r.flags & client::kOrientationTracked) == 0) continue;
      const auto j = static_cast<skel::JointIndex>(r.index);
      if (skeleton.info(j).parent == skel::kNoParent) continue;
      const Eigen::Quaterniond q = dem::exp_rot(Eigen::Vector3d(r.pose[0], r.pose[1], r.pose[2]));
      const double e = test::angle_between(q, it->second.joints[j].local);
      // The 2 × 26 OpenXR hand joints follow the 9 body joints; palm and
      // wrist are placed by the hand IMU, the others by the gloves.
      const std::string_view name = client::kJointNames[j];
      const bool glove = j >= 9 && name.find("_palm") == std::string_view::npos &&
                         name.find("_wrist") == std::string_view::npos;
      (glove ? finger : arm).push_back(e);
    }
  }
  ASSERT_GT(arm.size(), 500U);
  ASSERT_GT(finger.size(), 5000U);
  auto pct = [](std::vector<double> v, double p) {
    std::sort(v.begin(), v.end());
    return v[static_cast<std::size_t>(p * static_cast<double>(v.size() - 1))];
  };
  std::printf(
      "arm joints: median %.2f deg, p95 %.2f deg (%zu); hand joints: median %.2f, p95 "
      "%.2f (%zu)\n",
      pct(arm, 0.5) / kDeg, pct(arm, 0.95) / kDeg, arm.size(), pct(finger, 0.5) / kDeg,
      pct(finger, 0.95) / kDeg, finger.size());
  EXPECT_LT(pct(arm, 0.5), 15 * kDeg);
  EXPECT_LT(pct(arm, 0.95), 30 * kDeg);
  EXPECT_LT(pct(finger, 0.5), 3 * kDeg);
  EXPECT_LT(pct(finger, 0.95), 10 * kDeg);
}

}  // namespace
}  // namespace demtrack::daemon
