#include "devices/profiles/builtin_profiles.hpp"

#include <cstdlib>

#ifndef DEMTRACK_BUILTIN_PROFILE_DIR
#error \
    "devices/CMakeLists.txt defines DEMTRACK_BUILTIN_PROFILE_DIR (the source tree's devices/profiles)"
#endif

namespace demtrack {

std::string builtin_profile_dir() {
  const char* env = std::getenv("DEMTRACK_PROFILE_DIR");
  if (env != nullptr && *env != '\0') return env;
  return DEMTRACK_BUILTIN_PROFILE_DIR;
}

}  // namespace demtrack
