#include "daemon/config/config_profiles.hpp"

#include <filesystem>

namespace demtrack::daemon {

std::vector<std::string> profile_search_dirs(const std::vector<std::string>& profile_dirs) {
  std::vector<std::string> dirs = profile_dirs;
  dirs.push_back(builtin_profile_dir());
  return dirs;
}

const DeviceProfile* ProfileCatalog::find(std::string_view name) const {
  for (const auto& p : profiles) {
    if (p.name == name) return &p;
  }
  return nullptr;
}

std::string ProfileCatalog::names() const {
  std::string s;
  for (const auto& p : profiles) s += (s.empty() ? "" : ", ") + p.name;
  return s.empty() ? "(none)" : s;
}

ProfileCatalog load_profile_catalog(const std::vector<std::string>& dirs) {
  ProfileCatalog c;
  c.dirs = dirs;
  for (const auto& dir : dirs) {
    for (auto& r : load_profile_directory(dir)) {
      for (auto& e : r.errors) c.errors.push_back(std::move(e));
      if (r.profile && c.find(r.profile->name) == nullptr)
        c.profiles.push_back(std::move(*r.profile));
    }
  }
  return c;
}

}  // namespace demtrack::daemon
