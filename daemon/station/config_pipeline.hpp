// From a validated DaemonConfig to the PipelineConfig the pipeline runs:
// profiles resolved (the config's profile_dirs first, then the built-in
// folder), segment overrides applied, output period from the rate.
#pragma once

#include <optional>
#include <string>

#include "daemon/config/daemon_config.hpp"
#include "devices/pipeline/pipeline.hpp"

namespace demtrack::daemon {

/// Live: one PipelineDevice per [[device]] (slot = its name). Simulated:
/// the slots, profiles and HID descriptors of the trainee's devices (the
/// standard station when none are listed), as the station builds them
/// (daemon/station/sim_source.hpp). Replay: nullopt — a recording carries its own
/// pipeline configuration. nullopt with `error` naming the slot on failure;
/// the result also passes build_fuser_config() (devices/pipeline/pipeline_config.hpp).
std::optional<PipelineConfig> to_pipeline_config(const DaemonConfig& config, std::string& error);

/// The output period for a rate in Hz (1 … 1000), ns, rounded.
std::int64_t output_period_ns(double rate_hz);

/// What every station's pipeline takes from the configuration whatever its
/// devices: the body, the degraded-tracking policy, joint limits and
/// heading constraints, and the output period (output_period_ns; 0 for a
/// rate that is not a positive number). No devices.
PipelineConfig pipeline_settings(const DaemonConfig& config);

}  // namespace demtrack::daemon
