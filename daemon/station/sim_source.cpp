#include "daemon/station/sim_source.hpp"

#include <chrono>
#include <cmath>
#include <ctime>
#include <utility>

#include "daemon/config/config_profiles.hpp"
#include "daemon/station/config_pipeline.hpp"
#include "drivers/transport.hpp"

namespace demtrack::daemon {

sim::TraineeConfig resolve_trainee(const DaemonConfig& config, std::int64_t start_ns) {
  sim::TraineeConfig t = config.simulation.trainee;
  if (t.devices.empty()) {
    // The station a training PC has: the gloves, three trackers per arm
    // and one on the chest (the arms hang off the chest; without it the
    // upper arms have nothing to be measured against).
    sim::TraineeConfig standard = sim::TraineeConfig::standard_station(t.seed, true);
    t.devices = std::move(standard.devices);
  }
  t.body = config.user.body;
  t.start_ns = start_ns;
  if (t.profile_dirs.empty()) t.profile_dirs = config.profile_dirs;
  if (config.simulation.auto_calibrate && !t.calibration) {
    t.calibration = fusion::CalibrationPlan::full();
  }
  if (!config.simulation.auto_calibrate) t.calibration.reset();
  return t;
}

std::optional<PipelineConfig> pipeline_config_for(const sim::SimulatedTrainee& trainee,
                                                  const DaemonConfig& config, std::string& error) {
  const ProfileCatalog catalog = load_profile_catalog(profile_search_dirs(config.profile_dirs));
  if (!(config.fusion.output_rate_hz > 0) || !std::isfinite(config.fusion.output_rate_hz)) {
    error = "fusion.output_rate_hz must be a positive number";
    return std::nullopt;
  }
  PipelineConfig pc = pipeline_settings(config);
  const auto& specs = trainee.devices();
  for (std::size_t i = 0; i < specs.size(); ++i) {
    const sim::SimDeviceSpec& spec = specs[i];
    const DeviceProfile* profile = catalog.find(spec.profile);
    if (profile == nullptr) {
      error = "simulated device '" + spec.slot + "': profile '" + spec.profile +
              "' not found; known: " + catalog.names();
      return std::nullopt;
    }
    PipelineDevice d;
    d.slot = spec.slot;
    d.profile = *profile;
    if (!spec.segment.empty() && !d.profile.imus.empty()) d.profile.imus[0].segment = spec.segment;
    d.report_descriptor = trainee.report_descriptor(i);
    pc.devices.push_back(std::move(d));
  }
  return pc;
}

SimSource::SimSource(std::unique_ptr<sim::SimulatedTrainee> trainee, std::int64_t step_ns)
    : trainee_(std::move(trainee)), step_ns_(step_ns > 0 ? step_ns : 1'000'000) {}

SimSource::~SimSource() { stop(); }

std::vector<std::pair<std::string, std::string>> SimSource::initial_attachments() const {
  std::vector<std::pair<std::string, std::string>> out;
  for (const auto& d : trainee_->devices()) out.emplace_back(d.slot, d.device_id);
  return out;
}

void SimSource::start(SourceOutput& out, std::int64_t /*start_ns*/) {
  stopping_.store(false);
  thread_ = std::thread([this, &out] { run(out); });
}

void SimSource::stop() {
  stopping_.store(true);
  if (thread_.joinable()) thread_.join();
}

void SimSource::produce_until(std::int64_t t_ns, SourceOutput& out) {
  std::lock_guard lock(mutex_);
  scratch_.clear();
  trainee_->advance(t_ns, scratch_);
  for (Packet& p : scratch_) out.packet(std::move(p));
}

void SimSource::run(SourceOutput& out) {
  // Absolute deadlines, so the step does not drift with the work done.
  std::int64_t next = drivers::monotonic_ns();
  while (!stopping_.load(std::memory_order_relaxed)) {
    produce_until(drivers::monotonic_ns(), out);
    next += step_ns_;
    const std::int64_t now = drivers::monotonic_ns();
    if (next < now) next = now;  // behind (debugger, overload): no burst of catch-up steps
    timespec ts{};
    ts.tv_sec = static_cast<time_t>(next / 1'000'000'000);
    ts.tv_nsec = static_cast<long>(next % 1'000'000'000);
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
  }
}

}  // namespace demtrack::daemon
