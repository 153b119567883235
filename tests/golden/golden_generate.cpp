// golden_generate DIR: writes the golden recordings and their expected
// replay summaries into DIR (tests/golden/regenerate runs it on
// tests/golden/data). Each recording is a simulated standard station
// (sim/trainee/simulated_trainee.hpp, a fixed seed) with its pipeline
// configuration (sim/recording/recorded_pipeline.hpp) and raw packets; the expected
// summary is what replaying it through the pipeline gives.
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <string>

#include "sim/recording/recorded_pipeline.hpp"
#include "sim/recording/recording.hpp"
#include "sim/recording/replay_source.hpp"
#include "sim/trainee/simulated_trainee.hpp"
#include "sim/trainee/trainee_pipeline_config.hpp"
#include "tests/golden/golden_summary.hpp"

namespace {

using namespace demtrack;

constexpr std::int64_t kStart = 1'000'000'000;  // host time of motion time 0
constexpr std::int64_t kStep = 5'000'000;       // trainee advance step

struct Golden {
  std::string name;
  std::uint64_t seed = 1;
  bool calibration = false;
  double seconds = 4;  ///< recorded after the calibration prelude
  /// Fault injection at host time t (called before each advance).
  std::function<void(sim::SimulatedTrainee&, std::int64_t)> faults;
};

bool generate(const Golden& g, const std::filesystem::path& dir) {
  sim::TraineeConfig tc = sim::TraineeConfig::standard_station(g.seed);
  tc.start_ns = kStart;
  tc.session_s = std::max(1.0, g.seconds);
  if (g.calibration) tc.calibration = fusion::CalibrationPlan::standard(false);
  sim::SimulatedTrainee trainee(tc);
  // Each device's shipped profile with its segment and descriptor, at the
  // daemon's default 100 Hz output.
  std::optional<PipelineConfig> pc = sim::trainee_pipeline_config(trainee, 10'000'000);
  std::string error;
  std::map<std::string, std::string> attached;
  for (const auto& d : trainee.devices()) attached[d.slot] = d.device_id;

  const std::string path = (dir / (g.name + ".mcap")).string();
  mcap::WriterOptions wo;
  wo.chunk_size = 64 * 1024;
  wo.compression_level = 19;  // small files in the repository
  auto rec = mcap::Recorder::open_file(path, wo);
  for (std::size_t i = 0; i < trainee.devices().size(); ++i) {
    const auto& d = trainee.devices()[i];
    const auto& dev = pc->devices[i];
    rec->add_device({d.device_id, dev.profile.match.transport, dev.profile.codec, d.profile});
  }
  if (!sim::record_pipeline(*rec, *pc, attached, {}, kStart, error)) {
    std::cerr << g.name << ": " << error << "\n";
    return false;
  }
  const double prelude = g.calibration ? tc.calibration->duration_s() : 0.0;
  if (g.calibration) {
    rec->record_event(kStart, mcap::EventKind::state, sim::kCalibrationEventSource,
                      *sim::calibration_event_message(*tc.calibration), kStart);
  }
  const std::int64_t end = kStart + static_cast<std::int64_t>((prelude + g.seconds) * 1e9);
  std::vector<Packet> packets;
  for (std::int64_t t = kStart; t <= end; t += kStep) {
    if (g.faults) g.faults(trainee, t);
    packets.clear();
    trainee.advance(t, packets);
    for (const Packet& p : packets) rec->record_packet(p, t);
  }
  if (!rec->close()) {
    std::cerr << path << ": " << rec->error().message << "\n";
    return false;
  }

  sim::ReplayOptions ro;
  ro.speed = 0;
  auto src = sim::ReplaySource::open_file(path, ro, error);
  if (!src) {
    std::cerr << error << "\n";
    return false;
  }
  golden::Summary summary;
  src->run([&](const fusion::Frame& f) { summary.add(f); });
  std::ofstream((dir / (g.name + ".expected")).string(), std::ios::binary) << summary.text();
  std::cout << g.name << ": " << src->packets() << " packets, " << summary.frames() << " frames, "
            << std::filesystem::file_size(path) << " bytes\n";
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: golden_generate DIR\n";
    return 2;
  }
  const std::filesystem::path dir = argv[1];
  std::filesystem::create_directories(dir);
  std::vector<Golden> all;
  all.push_back({"station_calibrated", 1, true, 0.5, {}});
  all.push_back({"station_session", 2, false, 2.5, {}});
  // Right glove unplugged 0.5–1.2 s, the left hand IMU spewing 20 %
  // garbage 1.4–2.2 s.
  all.push_back({"station_faults", 3, false, 2.5, [](sim::SimulatedTrainee& t, std::int64_t now) {
                   const double s = static_cast<double>(now - kStart) * 1e-9;
                   std::size_t glove = 0, imu = 0;
                   for (std::size_t i = 0; i < t.devices().size(); ++i) {
                     if (t.devices()[i].slot == "right_glove") glove = i;
                     if (t.devices()[i].segment == "left_hand") imu = i;
                   }
                   t.set_plugged(glove, !(s >= 0.5 && s < 1.2));
                   t.set_garbage(imu, (s >= 1.4 && s < 2.2) ? 0.2 : 0.0);
                 }});
  bool ok = true;
  for (const Golden& g : all) ok = generate(g, dir) && ok;
  return ok ? 0 : 1;
}
