// Where the device profiles that ship with demtrack live, for every part
// that loads profiles by name (the daemon's configuration, the simulated
// trainee's devices).
#pragma once

#include <string>

namespace demtrack {

/// The built-in profile folder: $DEMTRACK_PROFILE_DIR if set and not
/// empty, else PREFIX/share/demtrack/profiles of an installed program,
/// else the source tree's devices/profiles for a program in its build
/// tree (devices/install_location.hpp), else /usr/share/demtrack/profiles.
std::string builtin_profile_dir();

}  // namespace demtrack
