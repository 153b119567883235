// `[source] kind = "replay"`: a recording through the station as live
// devices' packets, into every output (VMC, DEM stream, a frame sink, a
// recording of the replay) and the status; looped with the devices
// re-attached each lap; and the file errors a user sees.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <string>

#include "daemon/station/recording_sink.hpp"
#include "daemon/station/replay_station_source.hpp"
#include "daemon/station/station.hpp"
#include "sim/recording/replay_source.hpp"
#include "station_test_support.hpp"
#include "tests/source_root.hpp"

namespace demtrack::daemon {
namespace {

using test::CaptureSink;
using test::UdpReceiver;
using test::virtual_options;

std::string recording_path() {
  return demtrack::test::source_root() + "/tests/golden/data/station_calibrated.mcap";
}

DaemonConfig replay_config(bool loop) {
  DaemonConfig c;
  c.source = SourceKind::replay;
  c.replay.file = recording_path();
  c.replay.loop = loop;
  return c;
}

std::filesystem::path temp_file(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("replay_station_test." + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return dir / name;
}

TEST(ReplayStation, PlaysTheRecordingThroughEveryOutputAndTheStatus) {
  UdpReceiver vmc_rx, dem_rx;
  DaemonConfig c = replay_config(false);
  VmcOptions vmc;
  vmc.port = vmc_rx.port();
  vmc.rate_hz = 50;
  c.vmc.push_back(vmc);
  DemStreamOptions dem;
  dem.port = dem_rx.port();
  c.dem_streams.push_back(dem);

  std::string error;
  auto source = ReplayStationSource::open(c.replay, error);
  ASSERT_NE(source, nullptr) << error;
  const std::int64_t span = source->span_ns();
  const std::size_t packets = source->packets();

  const StationOptions so = virtual_options();
  auto station = Station::create(c, so, error);
  ASSERT_NE(station, nullptr) << error;
  auto capture = std::make_unique<CaptureSink>();
  CaptureSink* frames_sink = capture.get();
  station->add_sink(std::move(capture));
  RecordingOptions ro;
  ro.path = temp_file("replayed.mcap").string();
  std::filesystem::remove(ro.path);
  auto recording = RecordingSink::open(ro, station->skeleton(), error);
  ASSERT_NE(recording, nullptr) << error;
  station->set_recording(std::move(recording));
  ASSERT_TRUE(station->start(error)) << error;

  // Halfway: every recorded device streams, as live ones would.
  station->run_until(so.start_ns + span / 2);
  StationStatus mid = station->status();
  EXPECT_EQ(mid.source, "replay");
  ASSERT_FALSE(mid.devices.empty());
  for (const auto& d : mid.devices) {
    EXPECT_EQ(d.state, "replay") << d.slot;
    EXPECT_GT(d.packets, 0U) << d.slot;
  }
  EXPECT_GT(mid.frames, 0U);

  // After the end: the devices are gone, frames keep coming (degraded policy).
  station->run_until(so.start_ns + span + 500'000'000);
  station->flush_outputs();
  const StationStatus end = station->status();
  for (const auto& d : end.devices) {
    EXPECT_EQ(d.state, "gone") << d.slot;
    EXPECT_EQ(d.reason, "end of the recording") << d.slot;
  }
  ASSERT_EQ(end.outputs.size(), 3U);  // vmc, dem stream, the capture sink
  for (const auto& o : end.outputs) {
    EXPECT_GT(o.frames, 0U) << o.name;
    EXPECT_EQ(o.errors, 0U) << o.name << ": " << o.last_error;
  }
  station->stop();
  EXPECT_FALSE(vmc_rx.drain().empty());
  EXPECT_FALSE(dem_rx.drain().empty());

  // The frames are the recording's, bit-identical to what `demtrack
  // replay` computes (the same decode and fusion), at the station's times.
  sim::ReplayOptions ref_options;
  ref_options.speed = 0;
  auto ref = sim::ReplaySource::open_file(recording_path(), ref_options, error);
  ASSERT_NE(ref, nullptr) << error;
  std::map<std::int64_t, fusion::Frame> expected;
  ref->run([&](const fusion::Frame& f) { expected[f.t_ns - ref->start_ns()] = f; });
  std::size_t matched = 0;
  double worst = 0;
  for (const auto& f : frames_sink->frames()) {
    const auto it = expected.find(f.t_ns - so.start_ns);
    if (it == expected.end()) continue;
    ++matched;
    for (std::size_t j = 0; j < f.joints.size(); ++j) {
      worst = std::max(worst, (f.joints[j].pose.rot - it->second.joints[j].pose.rot).norm());
    }
  }
  EXPECT_EQ(matched, expected.size());
  EXPECT_EQ(worst, 0.0);  // bit-identical

  // The replay's own recording holds every packet again.
  auto again = sim::ReplaySource::open_file(ro.path, ref_options, error);
  ASSERT_NE(again, nullptr) << error;
  EXPECT_EQ(again->packets(), packets);
  std::filesystem::remove_all(temp_file("").parent_path());
}

TEST(ReplayStation, LoopsWithTheDevicesAttachedAgainEachLap) {
  std::string error;
  const DaemonConfig c = replay_config(true);
  auto source = ReplayStationSource::open(c.replay, error);
  ASSERT_NE(source, nullptr) << error;
  const std::int64_t lap = source->lap_ns();
  const StationOptions so = virtual_options();
  auto station = Station::create(c, so, error);
  ASSERT_NE(station, nullptr) << error;
  ASSERT_TRUE(station->start(error)) << error;
  station->run_until(so.start_ns + lap);
  const StationStatus one = station->status();
  station->run_until(so.start_ns + 2 * lap + lap / 2);
  const StationStatus later = station->status();
  for (const auto& d : later.devices) {
    EXPECT_EQ(d.state, "replay") << d.slot;
    EXPECT_NE(d.reason.find("lap 3 of "), std::string::npos) << d.reason;
  }
  // Lap 3 is halfway: two and a half laps of frames, not one.
  EXPECT_GT(later.frames, one.frames * 2);
  station->stop();
}

TEST(ReplayStation, ANonMcapFileSaysSo) {
  DaemonConfig c = replay_config(false);
  c.replay.file = demtrack::test::source_root() + "/README.md";
  std::string error;
  EXPECT_EQ(Station::create(c, virtual_options(), error), nullptr);
  EXPECT_NE(error.find("README.md: not an MCAP file"), std::string::npos) << error;
}

TEST(ReplayStation, AMissingFileNamesTheOsError) {
  DaemonConfig c = replay_config(false);
  c.replay.file = "/nonexistent/session.mcap";
  std::string error;
  EXPECT_EQ(Station::create(c, virtual_options(), error), nullptr);
  EXPECT_NE(error.find("/nonexistent/session.mcap"), std::string::npos) << error;
  EXPECT_NE(error.find("No such file or directory"), std::string::npos) << error;
}

}  // namespace
}  // namespace demtrack::daemon
