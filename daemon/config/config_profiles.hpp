// Where demtrackd finds device profiles: the configuration's profile_dirs
// first, then the built-in profiles (the source tree's devices/profiles,
// or $DEMTRACK_PROFILE_DIR when set). A profile is known by its `name`
// field; the first folder that has a name wins, so a site can shadow a
// built-in profile with its own file.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "devices/profiles/builtin_profiles.hpp"
#include "devices/profiles/device_profile.hpp"

namespace demtrack::daemon {

/// `profile_dirs` followed by builtin_profile_dir().
std::vector<std::string> profile_search_dirs(const std::vector<std::string>& profile_dirs);

/// Every loadable profile of the search folders.
struct ProfileCatalog {
  std::vector<std::string> dirs;        ///< searched, in order
  std::vector<DeviceProfile> profiles;  ///< first of each name
  std::vector<ProfileError> errors;     ///< broken profile files (not fatal: they are skipped)

  const DeviceProfile* find(std::string_view name) const;
  /// "a, b, c" (for "not found; known: ..." messages).
  std::string names() const;
};

ProfileCatalog load_profile_catalog(const std::vector<std::string>& dirs);

}  // namespace demtrack::daemon
