// Internal to the config loader: one function per configuration section,
// each reading its table into DaemonConfig and recording its errors.
#pragma once

#include <string>

#include "daemon/config/config_checker.hpp"
#include "daemon/config/config_profiles.hpp"
#include "daemon/config/daemon_config.hpp"

namespace demtrack::daemon::config_detail {

/// What every section parser needs.
struct Context {
  ConfigChecker& check;
  const ProfileCatalog& profiles;
  std::string base_dir;  ///< folder of the config file, for relative paths
  std::string resolve(const std::string& path) const;
};

void parse_simulation(Context& c, const toml::table& t, DaemonConfig& out);
void parse_devices(Context& c, const toml::table& root, DaemonConfig& out);
void parse_outputs(Context& c, const toml::table& t, DaemonConfig& out);

}  // namespace demtrack::daemon::config_detail
