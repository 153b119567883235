#include "devices/profiles/builtin_profiles.hpp"

#include <cstdlib>

#include "devices/install_location.hpp"

namespace demtrack {

std::string builtin_profile_dir() {
  // NOLINTNEXTLINE(concurrency-mt-unsafe): read before any thread could setenv()
  const char* env = std::getenv("DEMTRACK_PROFILE_DIR");
  if (env != nullptr && *env != '\0') return env;
  if (const auto prefix = installed_prefix()) return *prefix + "/share/demtrack/profiles";
  if (const auto tree = build_source_tree()) return *tree + "/devices/profiles";
  // Neither installed nor in a build tree (a program copied elsewhere):
  // the system's installation, whose absence the profile loader reports.
  return "/usr/share/demtrack/profiles";
}

}  // namespace demtrack
