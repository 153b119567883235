#include "devices/install_location.hpp"

#include <filesystem>
#include <fstream>
#include <system_error>

namespace demtrack {

namespace {

namespace fs = std::filesystem;

constexpr int kBuildTreeDepth = 4;  // tests sit in build/<preset>/tests/<area>/
constexpr std::string_view kSourceDirKey = "demtrack_SOURCE_DIR:STATIC=";

bool is_dir(const fs::path& p) {
  std::error_code ec;
  return fs::is_directory(p, ec);
}

std::optional<std::string> source_dir_in_cache(const fs::path& cache) {
  std::ifstream in(cache);
  std::string line;
  while (std::getline(in, line)) {
    if (line.starts_with(kSourceDirKey)) return line.substr(kSourceDirKey.size());
  }
  return std::nullopt;
}

}  // namespace

std::string program_dir() {
  // Computed once: the executable does not move while it runs.
  static const std::string dir = [] {
    std::error_code ec;
    const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
    return ec ? std::string() : exe.parent_path().string();
  }();
  return dir;
}

std::optional<std::string> installed_prefix() {
  static const std::optional<std::string> prefix = []() -> std::optional<std::string> {
    const fs::path dir = program_dir();
    if (dir.empty() || dir.filename() != "bin") return std::nullopt;
    const fs::path p = dir.parent_path();
    if (!is_dir(p / "share/demtrack/profiles")) return std::nullopt;
    return p.string();
  }();
  return prefix;
}

std::optional<std::string> build_source_tree() {
  static const std::optional<std::string> tree = []() -> std::optional<std::string> {
    fs::path dir = program_dir();
    if (dir.empty()) return std::nullopt;
    for (int up = 0; up <= kBuildTreeDepth && !dir.empty(); ++up, dir = dir.parent_path()) {
      std::error_code ec;
      if (fs::is_regular_file(dir / "CMakeCache.txt", ec)) {
        auto src = source_dir_in_cache(dir / "CMakeCache.txt");
        if (src && is_dir(fs::path(*src) / "devices/profiles")) return src;
        return std::nullopt;  // another project's build tree
      }
      if (dir == dir.root_path()) break;
    }
    return std::nullopt;
  }();
  return tree;
}

std::string installed_config_dir(const std::string& prefix) {
  const fs::path p(prefix);
  // The FHS puts /usr's configuration in /etc (GNUInstallDirs does the
  // same); a root unpacked elsewhere keeps that shape below it.
  if (p.filename() == "usr") return (p.parent_path() / "etc/demtrack").string();
  return (p / "etc/demtrack").string();
}

}  // namespace demtrack
