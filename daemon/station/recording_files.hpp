// Where a session's recording goes, and what a crash left behind there.
//
// `[recording] path` is a folder when it ends in '/' or names an existing
// folder: each session then writes
// `<folder>/<station>-<UTC yyyymmddThhmmssZ>.mcap` (the station is the
// host name; a folder given with '/' that does not exist yet is created,
// its parent must exist). Anything else is a file name. Either way an
// existing file is never truncated: a name already taken gets "-1", "-2",
// ... before its extension (mcap::OpenMode::create_new), and the file
// being written is held with flock() so a scan can tell it from one cut
// by a crash.
//
// At start, demtrackd looks for recordings of its own that were never
// finished (no MCAP footer: the daemon was killed, or the machine lost
// power) in the same place — in a folder every `<station>-*.mcap`, for a
// file name that name and its "-N" variants — and rebuilds each beside
// itself as `<name>.recovered.mcap` (sim/mcap/mcap_recover.hpp). The cut
// original is kept as it is; one that already has its `.recovered.mcap`,
// or that a running recorder holds, is left alone.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "sim/mcap/mcap_writer.hpp"

namespace demtrack::daemon {

/// The host name with anything but letters, digits, '_' and '-' as '-'
/// ("station" when there is none).
std::string station_name();

/// "<station>-<UTC yyyymmddThhmmssZ>.mcap" for CLOCK_REALTIME `realtime_ns`.
std::string session_file_name(std::string_view station, std::int64_t realtime_ns);

/// "dir/name-<n>.ext" for "dir/name.ext" (n >= 1); "-<n>" appended when
/// there is no extension.
std::string numbered_path(const std::string& path, int n);

/// True when `configured` names a folder (see above).
bool is_folder_path(const std::string& configured);

struct OpenedRecordingFile {
  std::unique_ptr<mcap::FileOutput> output;  ///< nullptr on failure
  std::string path;                          ///< the file opened (or tried last)
  std::string error;                         ///< why not, with the OS error
  int sys_errno = 0;
};

/// Opens a new file for the session (create_new, never truncating).
OpenedRecordingFile open_recording_file(const std::string& configured, std::string_view station,
                                        std::int64_t realtime_ns);

/// One unfinished recording found at start.
struct UnfinishedRecording {
  std::string path;
  std::uint64_t bytes = 0;
  bool recovered = false;
  std::string recovered_path;  ///< `<name>.recovered.mcap`
  std::uint64_t messages = 0;  ///< messages saved
  std::uint64_t chunks = 0;    ///< complete chunks kept
  std::string error;           ///< why it could not be recovered
};

/// "<name>.recovered.mcap" for "<name>.mcap" (also what `demtrack recover`
/// writes by default).
std::string recovered_path_for(const std::string& path);

/// Finds this station's unfinished recordings where `configured` points
/// and recovers each (see above), in name order.
std::vector<UnfinishedRecording> recover_unfinished(const std::string& configured,
                                                    std::string_view station);

}  // namespace demtrack::daemon
