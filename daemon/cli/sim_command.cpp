#include "daemon/cli/sim_command.hpp"

#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <iostream>
#include <map>
#include <memory>
#include <thread>
#include <vector>

#include "daemon/config/daemon_config.hpp"
#include "daemon/station/recording_sink.hpp"
#include "daemon/station/sim_source.hpp"
#include "devices/pipeline/pipeline.hpp"
#include "sim/recording/recorded_pipeline.hpp"
#include "sim/trainee/simulated_trainee.hpp"

namespace demtrack::daemon {

namespace {

constexpr std::int64_t kStartNs = 1'000'000'000;  // host time of motion time 0
constexpr std::int64_t kStepNs = 5'000'000;       // trainee advance step

std::int64_t period_for(double rate_hz) {
  return static_cast<std::int64_t>(std::llround(1e9 / rate_hz));
}

}  // namespace

fusion::Frame truth_frame(const sim::TruthFrame& truth, const skel::Skeleton& skeleton,
                          std::int64_t t_ns) {
  fusion::Frame f;
  f.t_ns = t_ns;
  for (std::size_t j = 0; j < skel::kJointCount; ++j) {
    const sim::JointTruth& jt = truth.joints[j];
    fusion::JointState& s = f.joints[j];
    const auto index = static_cast<skel::JointIndex>(j);
    s.local = dem::from_rotation_translation(jt.local, skeleton.info(index).rest_offset);
    s.pose = dem::log(s.local);
    s.twist.ang = jt.omega_local;
    s.twist.lin = Eigen::Vector3d::Zero();
    s.rates =
        dem::Dem{dem::left_jacobian_inv(s.pose.rot) * jt.omega_local, Eigen::Vector3d::Zero()};
    s.world = jt.world;
    s.angular_velocity_world = jt.omega_world;
    s.velocity_world = jt.velocity;
    s.flags.orientation_valid = s.flags.orientation_tracked = true;
    s.flags.angular_velocity_valid = s.flags.linear_velocity_valid = true;
    s.flags.source = fusion::PoseSource::exact;
  }
  return f;
}

int run_sim_command(const SimCommandOptions& o, std::ostream& out, std::ostream& err) {
  if (o.output.empty()) {
    err << "demtrack sim: -o OUT.mcap is required\n";
    return 1;
  }
  if (!(o.duration_s > 0) || !std::isfinite(o.duration_s) || o.duration_s > 24 * 3600) {
    err << "demtrack sim: --duration must be in (0, 86400] s\n";
    return 1;
  }
  if (!(o.rate_hz >= 1 && o.rate_hz <= 1000)) {
    err << "demtrack sim: --rate must be 1 … 1000 Hz\n";
    return 1;
  }
  DaemonConfig config;  // the documented defaults: the standard station
  config.simulation.trainee.seed = o.seed;
  config.simulation.trainee.session_s = std::max(1.0, o.duration_s);
  config.simulation.auto_calibrate = o.calibration;
  config.fusion.output_rate_hz = o.rate_hz;
  sim::TraineeConfig tc = resolve_trainee(config, kStartNs);
  std::unique_ptr<sim::SimulatedTrainee> trainee;
  try {
    trainee = std::make_unique<sim::SimulatedTrainee>(tc);
  } catch (const std::exception& e) {
    err << "demtrack sim: " << e.what() << '\n';
    return 1;
  }
  std::string error;
  std::optional<PipelineConfig> pc = pipeline_config_for(*trainee, config, error);
  if (!pc) {
    err << "demtrack sim: " << error << '\n';
    return 1;
  }
  pc->output_period_ns = period_for(o.rate_hz);
  auto pipeline = Pipeline::create(*pc, error);
  if (!pipeline) {
    err << "demtrack sim: " << error << '\n';
    return 1;
  }
  std::map<std::string, std::string> attached;
  for (const auto& d : trainee->devices()) {
    attached[d.slot] = d.device_id;
    if (auto why = pipeline->attach(d.slot, d.device_id)) {
      err << "demtrack sim: " << *why << '\n';
      return 1;
    }
  }
  RecordingOptions ro;
  ro.path = o.output;
  auto recording = RecordingSink::open(ro, trainee->skeleton(), error);
  if (!recording || !recording->write_header(*pc, attached, {}, {}, kStartNs, error)) {
    err << "demtrack sim: " << o.output << ": " << error << '\n';
    return 1;
  }
  pipeline->set_sample_observer(recording.get());
  double end_s = o.duration_s;
  if (tc.calibration) {
    pipeline->start_calibration(*tc.calibration, kStartNs);
    if (const auto message = sim::calibration_event_message(*tc.calibration))
      recording->event(kStartNs, mcap::EventKind::state, std::string(sim::kCalibrationEventSource),
                       *message);
    end_s += tc.calibration->duration_s();
  }
  const std::int64_t end_ns = kStartNs + static_cast<std::int64_t>(std::llround(end_s * 1e9));
  std::uint64_t frames = 0, packets = 0;
  const auto on_frame = [&](const fusion::Frame& f) {
    recording->frame(std::make_shared<const fusion::Frame>(f));
    recording->ground_truth(to_frame_record(
        truth_frame(trainee->truth(f.t_ns), trainee->skeleton(), f.t_ns), trainee->skeleton()));
    ++frames;
  };
  std::vector<Packet> batch;
  for (std::int64_t t = kStartNs; t <= end_ns; t += kStepNs) {
    // Offline: wait for the writer rather than let the bounded queue drop.
    while (recording->backlog() > recording->capacity() / 2) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    batch.clear();
    trainee->advance(t, batch);
    for (const Packet& p : batch) {
      recording->packet(p);
      pipeline->push(p, on_frame);
      ++packets;
    }
  }
  // No final advance_to(): replay emits the ticks before its last packet
  // only, and the recorded /frames must be exactly what replay gives.
  recording->close();
  const RecordingStatus st = recording->status();
  if (!st.error.empty()) {
    err << "demtrack sim: " << o.output << ": " << st.error << '\n';
    return 1;
  }
  out << "demtrack sim: " << packets << " packets, " << frames << " frames (" << end_s
      << " s simulated, seed " << o.seed << ") to " << o.output << '\n';
  if (st.dropped > 0) out << "  " << st.dropped << " records dropped by the recording queue\n";
  return 0;
}

void add_sim_command(CLI::App& app, int& exit_code) {
  auto opts = std::make_shared<SimCommandOptions>();
  CLI::App* cmd = app.add_subcommand(
      "sim",
      "Record a simulated trainee (standard station) with ground truth, as fast as possible");
  cmd->add_option("-o,--output", opts->output, "the .mcap file to write")->required();
  cmd->add_option("--seed", opts->seed, "simulation seed (same seed, same bytes)");
  cmd->add_option("--duration", opts->duration_s, "seconds of session after the calibration");
  cmd->add_option("--rate", opts->rate_hz, "output frames per second (1 … 1000)");
  cmd->add_flag("!--no-calibration", opts->calibration, "skip the calibration plan");
  cmd->footer("Exit codes: 0 written; 1 bad arguments or the file could not be written.");
  cmd->callback([opts, &exit_code] { exit_code = run_sim_command(*opts, std::cout, std::cerr); });
}

}  // namespace demtrack::daemon
