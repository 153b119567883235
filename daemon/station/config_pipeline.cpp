#include "daemon/station/config_pipeline.hpp"

#include <cmath>
#include <exception>

#include "daemon/config/config_profiles.hpp"
#include "daemon/station/sim_source.hpp"
#include "devices/pipeline/pipeline_config.hpp"

namespace demtrack::daemon {

namespace {

std::optional<PipelineConfig> live_pipeline(const DaemonConfig& config, std::string& error) {
  const ProfileCatalog catalog = load_profile_catalog(profile_search_dirs(config.profile_dirs));
  PipelineConfig pc = pipeline_settings(config);
  for (const auto& dev : config.devices) {
    const DeviceProfile* profile = catalog.find(dev.profile);
    if (profile == nullptr) {
      error = "device '" + dev.slot + "': profile '" + dev.profile +
              "' not found; known: " + catalog.names();
      return std::nullopt;
    }
    PipelineDevice d;
    d.slot = dev.slot;
    d.profile = *profile;
    d.profile.match = dev.match;  // narrowed by the config (serial, interface, …)
    if (dev.segment) {
      // One profile, many trackers: the override places sensor 0.
      bool placed = false;
      for (auto& imu : d.profile.imus) {
        if (imu.sensor == 0) {
          imu.segment = *dev.segment;
          placed = true;
        }
      }
      if (!placed) {
        error = "device '" + dev.slot + "': profile '" + dev.profile +
                "' has no IMU sensor 0 for the segment override";
        return std::nullopt;
      }
    }
    pc.devices.push_back(std::move(d));
  }
  return pc;
}

}  // namespace

std::int64_t output_period_ns(double rate_hz) {
  if (!std::isfinite(rate_hz) || rate_hz <= 0) return 0;  // rejected by build_fuser_config
  return std::llround(1e9 / rate_hz);
}

PipelineConfig pipeline_settings(const DaemonConfig& config) {
  PipelineConfig pc;
  pc.body = config.user.body;
  pc.degrade = config.fusion.degrade;
  pc.joint_limits = config.fusion.joint_limits;
  pc.joint_heading = config.fusion.joint_heading;
  pc.output_period_ns = output_period_ns(config.fusion.output_rate_hz);
  pc.output_delay_ns = config.fusion.output_delay_ns;
  return pc;
}

std::optional<PipelineConfig> to_pipeline_config(const DaemonConfig& config, std::string& error) {
  std::optional<PipelineConfig> pc;
  switch (config.source) {
    case SourceKind::live: pc = live_pipeline(config, error); break;
    case SourceKind::simulated:
      try {
        const sim::SimulatedTrainee trainee(resolve_trainee(config, 0));
        pc = pipeline_config_for(trainee, config, error);
      } catch (const std::exception& e) {
        error = std::string("simulation: ") + e.what();
        return std::nullopt;
      }
      break;
    case SourceKind::replay:
      error = "source kind \"replay\": the recording carries its own pipeline configuration";
      return std::nullopt;
  }
  if (!pc) return std::nullopt;
  if (!build_fuser_config(*pc, error)) return std::nullopt;
  return pc;
}

}  // namespace demtrack::daemon
