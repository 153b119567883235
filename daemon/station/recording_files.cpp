#include "daemon/station/recording_files.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cerrno>
#include <ctime>
#include <filesystem>
#include <system_error>

#include "sim/mcap/mcap_recover.hpp"

namespace demtrack::daemon {

namespace fs = std::filesystem;

namespace {

// Names tried before giving up on a taken name ("-1" ... "-999").
constexpr int kMaxNumbered = 999;
constexpr std::string_view kRecoveredSuffix = ".recovered.mcap";

bool ends_with(std::string_view s, std::string_view tail) {
  return s.size() >= tail.size() && s.substr(s.size() - tail.size()) == tail;
}

bool all_digits(std::string_view s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) {
    return std::isdigit(static_cast<unsigned char>(c)) != 0;
  });
}

// Where recordings are looked for, and which names in it are ours.
struct Place {
  fs::path folder;
  bool folder_mode = false;
  std::string station_prefix;  // folder mode: "<station>-"
  std::string stem, ext;       // file mode: the configured name's parts

  bool ours(const std::string& name) const {
    if (ends_with(name, kRecoveredSuffix)) return false;
    if (folder_mode) return name.starts_with(station_prefix) && ends_with(name, ".mcap");
    if (!name.starts_with(stem) || !ends_with(name, ext)) return false;
    if (name.size() == stem.size() + ext.size()) return true;
    const std::string_view middle =
        std::string_view(name).substr(stem.size(), name.size() - stem.size() - ext.size());
    return middle.size() >= 2 && middle[0] == '-' && all_digits(middle.substr(1));
  }
};

Place place_of(const std::string& configured, std::string_view station) {
  Place p;
  if (is_folder_path(configured)) {
    p.folder_mode = true;
    p.folder = fs::path(configured);
    p.station_prefix = std::string(station) + "-";
  } else {
    const fs::path f(configured);
    p.folder = f.has_parent_path() ? f.parent_path() : fs::path(".");
    p.stem = f.stem().string();
    p.ext = f.extension().string();
  }
  return p;
}

}  // namespace

std::string station_name() {
  std::array<char, 256> host{};
  std::string name;
  if (::gethostname(host.data(), host.size() - 1) == 0) name = host.data();
  for (char& c : name) {
    const auto u = static_cast<unsigned char>(c);
    if (std::isalnum(u) == 0 && c != '_' && c != '-') c = '-';
  }
  return name.empty() ? std::string("station") : name;
}

std::string session_file_name(std::string_view station, std::int64_t realtime_ns) {
  const std::time_t secs = static_cast<std::time_t>(realtime_ns / 1'000'000'000);
  std::tm utc{};
  ::gmtime_r(&secs, &utc);
  std::array<char, 32> stamp{};
  const std::size_t n = std::strftime(stamp.data(), stamp.size(), "%Y%m%dT%H%M%SZ", &utc);
  return std::string(station) + "-" + std::string(stamp.data(), n) + ".mcap";
}

std::string numbered_path(const std::string& path, int n) {
  const fs::path p(path);
  const std::string ext = p.extension().string();
  const std::string base = path.substr(0, path.size() - ext.size());
  return base + "-" + std::to_string(n) + ext;
}

bool is_folder_path(const std::string& configured) {
  if (!configured.empty() && configured.back() == '/') return true;
  std::error_code ec;
  return fs::is_directory(configured, ec);
}

std::string recovered_path_for(const std::string& path) {
  if (ends_with(path, ".mcap"))
    return path.substr(0, path.size() - 5) + std::string(kRecoveredSuffix);
  return path + std::string(kRecoveredSuffix);
}

OpenedRecordingFile open_recording_file(const std::string& configured, std::string_view station,
                                        std::int64_t realtime_ns) {
  OpenedRecordingFile r;
  std::string first = configured;
  if (is_folder_path(configured)) {
    std::string folder = configured;
    while (folder.size() > 1 && folder.back() == '/') folder.pop_back();
    if (::mkdir(folder.c_str(), 0755) != 0 && errno != EEXIST) {
      r.sys_errno = errno;
      r.path = folder;
      r.error = "cannot create the recording folder " + folder + ": " + mcap::errno_text(errno);
      return r;
    }
    first = (fs::path(folder) / session_file_name(station, realtime_ns)).string();
  }
  for (int n = 0; n <= kMaxNumbered; ++n) {
    r.path = n == 0 ? first : numbered_path(first, n);
    r.output = mcap::FileOutput::open(r.path, r.error, mcap::OpenMode::create_new, &r.sys_errno);
    if (r.output) {
      r.error.clear();
      r.sys_errno = 0;
      return r;
    }
    if (r.sys_errno != EEXIST) return r;
  }
  r.error = "cannot open a recording file: " + first + " and its -1 ... -" +
            std::to_string(kMaxNumbered) + " variants all exist";
  return r;
}

std::vector<UnfinishedRecording> recover_unfinished(const std::string& configured,
                                                    std::string_view station) {
  std::vector<UnfinishedRecording> found;
  const Place place = place_of(configured, station);
  std::error_code ec;
  std::vector<std::string> names;
  for (fs::directory_iterator it(place.folder, ec), end; !ec && it != end; it.increment(ec)) {
    std::error_code type_ec;
    if (!it->is_regular_file(type_ec)) continue;
    const std::string name = it->path().filename().string();
    if (place.ours(name)) names.push_back(name);
  }
  std::sort(names.begin(), names.end());
  for (const std::string& name : names) {
    const std::string path = (place.folder / name).string();
    const mcap::FileEnds ends = mcap::inspect_file_ends(path);
    // Only demtrack's own recordings, and only those a crash cut short.
    if (!ends.readable || !ends.mcap || ends.profile != "demtrack" || ends.finished) continue;
    const std::string recovered = recovered_path_for(path);
    if (fs::exists(recovered, ec)) continue;  // recovered at an earlier start
    if (mcap::file_in_use(path)) continue;    // a running recorder is writing it
    UnfinishedRecording u;
    u.path = path;
    u.bytes = ends.size;
    u.recovered_path = recovered;
    const mcap::RecoverReport rep = mcap::recover_file(path, recovered);
    u.recovered = rep.ok;
    u.messages = rep.messages;
    u.chunks = rep.chunks_kept;
    if (!rep.ok) {
      u.error = rep.error;
      // A half-written output is no recovery; the original stays for a
      // later try (`demtrack recover`). One we could not create is not ours.
      if (!rep.error.starts_with("cannot open ")) fs::remove(recovered, ec);
    }
    found.push_back(std::move(u));
  }
  return found;
}

}  // namespace demtrack::daemon
