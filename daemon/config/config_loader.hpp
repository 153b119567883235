// Loads and validates demtrackd's TOML configuration into DaemonConfig.
// The format is documented in daemon/config/README.md; the documented
// default is daemon/config/demtrackd.toml.
//
// Validation is strict and complete: unknown keys (the message lists the
// allowed ones), wrong types, out-of-range values, missing required keys,
// unknown profiles, duplicate device names and two outputs on one
// address:port are all reported, every one with file:line:column and the
// dotted key, sorted by position. A config is returned only when there
// are no errors.
//
// Relative paths in the file (profile_dirs, replay.file, user.calibration,
// recording.path) are resolved against the folder of the config file.
//
// Simulated source: [simulation] with station = "standard" (the default)
// leaves simulation.trainee.devices empty, meaning
// sim::TraineeConfig::standard_station(); see resolved_trainee() in
// daemon/station/config_pipeline.hpp.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "daemon/config/daemon_config.hpp"
#include "devices/toml/toml_error.hpp"

namespace demtrack::daemon {

/// A configuration error: file, line, column, dotted key, message
/// (daemon/config/config_checker.hpp).
using ConfigError = TomlError;

struct ConfigLoadResult {
  std::optional<DaemonConfig> config;  ///< set exactly when errors is empty
  std::vector<ConfigError> errors;
};

/// Parses configuration text; `file` names it in errors and anchors
/// relative paths. Profiles are looked up in the file's profile_dirs and
/// the built-in folder (daemon/config/config_profiles.hpp).
ConfigLoadResult parse_config(std::string_view text, const std::string& file);
/// Reads and parses a configuration file.
ConfigLoadResult load_config(const std::string& path);

/// True for a literal IPv4 or IPv6 address, or "localhost".
bool is_valid_address(std::string_view address);

std::string_view to_string(SourceKind k);

}  // namespace demtrack::daemon
