// Internal to the config loader: one function per configuration section,
// each reading its table into DaemonConfig and recording its errors.
#pragma once

#include <string>
#include <string_view>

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
  /// A Unix socket path (already resolved) that must fit sockaddr_un's
  /// sun_path with its NUL (107 bytes on Linux); an error at t[key] when not.
  void check_socket_path(const toml::table& t, const std::string& table_path, std::string_view key,
                         const std::string& resolved);
};

void parse_simulation(Context& c, const toml::table& t, DaemonConfig& out);
void parse_devices(Context& c, const toml::table& root, DaemonConfig& out);
void parse_outputs(Context& c, const toml::table& t, DaemonConfig& out);

}  // namespace demtrack::daemon::config_detail
