// Where the device profiles that ship with demtrack live, for every part
// that loads profiles by name (the daemon's configuration, the simulated
// trainee's devices).
#pragma once

#include <string>

namespace demtrack {

/// The built-in profile folder: $DEMTRACK_PROFILE_DIR if set and not
/// empty, else the source tree's devices/profiles (a compile definition
/// in devices/CMakeLists.txt).
std::string builtin_profile_dir();

}  // namespace demtrack
