// The simulated station as a source: a SimulatedTrainee advanced against
// the station's clock in small steps, its devices attached at start.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "daemon/config/daemon_config.hpp"
#include "daemon/station/station_source.hpp"
#include "devices/pipeline/pipeline.hpp"
#include "sim/trainee/simulated_trainee.hpp"

namespace demtrack::daemon {

/// The trainee configuration a SimulationConfig means: its devices, or the
/// standard station when it lists none; body and profile folders from the
/// daemon configuration; the calibration plan performed at the start
/// when auto_calibrate is on.
sim::TraineeConfig resolve_trainee(const DaemonConfig& config, std::int64_t start_ns);

/// The pipeline configuration for a simulated trainee: one slot per
/// simulated device with its profile (from `profile_dirs` and the built-in
/// folder; IMU segment overrides applied) and the HID descriptors of HID
/// Sensor devices. nullopt with `error` naming the slot.
std::optional<PipelineConfig> pipeline_config_for(const sim::SimulatedTrainee& trainee,
                                                  const DaemonConfig& config, std::string& error);

class SimSource final : public StationSource {
 public:
  /// `step_ns`: how often the realtime thread advances the trainee.
  SimSource(std::unique_ptr<sim::SimulatedTrainee> trainee, std::int64_t step_ns = 1'000'000);
  ~SimSource() override;

  std::string_view kind() const override { return "simulated"; }
  std::vector<std::pair<std::string, std::string>> initial_attachments() const override;
  void start(SourceOutput& out, std::int64_t start_ns) override;
  void stop() override;
  void produce_until(std::int64_t t_ns, SourceOutput& out) override;

  /// The trainee, for fault injection and ground truth. Calls are
  /// serialised with the source's thread.
  template <typename F>
  auto with_trainee(F&& f) {
    std::lock_guard lock(mutex_);
    return f(*trainee_);
  }

 private:
  void run(SourceOutput& out);

  std::unique_ptr<sim::SimulatedTrainee> trainee_;
  std::int64_t step_ns_;
  std::mutex mutex_;  // guards trainee_ between the thread and with_trainee()
  std::vector<Packet> scratch_;
  std::atomic<bool> stopping_{false};
  std::thread thread_;
};

}  // namespace demtrack::daemon
