// The one way the project reads a whole input file as text (configuration,
// device profiles, calibration files, DBC databases, BVH clips): only a
// regular file, and only up to a cap per kind of file, so `-c /dev/zero`
// is refused at once instead of reading until memory runs out, a directory
// is an error instead of an empty document, and a FIFO never blocks the
// reader.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

namespace demtrack {

inline constexpr std::uint64_t kMiB = std::uint64_t{1} << 20U;
/// demtrackd's configuration, device profiles, calibration files, joint maps (bytes).
inline constexpr std::uint64_t kMaxSettingsFileBytes = kMiB;
/// DBC databases (bytes): a whole vehicle's bus runs to a few MiB.
inline constexpr std::uint64_t kMaxDbcFileBytes = 16 * kMiB;
/// BVH motion clips (bytes): hours of motion capture at 120 Hz.
inline constexpr std::uint64_t kMaxBvhFileBytes = 256 * kMiB;

/// The whole file at `path`, at most `max_bytes` long. nullopt with
/// `error` set, without the path (callers add it in their own style):
///   "cannot open file"                              (missing, no permission)
///   "not a regular file (a directory)"              (or "a character device", "a FIFO", ...)
///   "larger than 1 MiB (1048577 bytes)"             (the cap, then the size found)
///   "cannot read file: <errno text>"
std::optional<std::string> read_text_file(const std::string& path, std::uint64_t max_bytes,
                                          std::string& error);

/// "1 MiB", "16 MiB", or "1000 bytes" for a cap that is not whole MiB.
std::string byte_size_text(std::uint64_t bytes);

}  // namespace demtrack
