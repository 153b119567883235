// StationStatus as one JSON document: what the status socket serves
// (daemon/status/status_server.hpp) and `demtrack status --json` prints.
//
// Shape: an object whose keys are StationStatus's field names (snake_case,
// as in daemon/status/station_status.hpp), nested objects for recording and
// calibration, arrays for devices and outputs, and "sides" as an object
// {"left": {...}, "right": {...}}. Units are in the key names where they
// matter (uptime_s, latency_ms, pipeline_latency_p50_us, now_ns: CLOCK_MONOTONIC).
// Non-finite numbers are written as null, so the document is always valid
// JSON; counts and now_ns are JSON integers, doubles always have a '.' or
// an exponent (100.0) and read back bit-identical; strings are
// escaped per RFC 8259 (control characters escaped, invalid UTF-8 bytes
// replaced by U+FFFD, valid UTF-8 kept as is).
#pragma once

#include <optional>
#include <string>
#include <string_view>

#include "daemon/status/station_status.hpp"

namespace demtrack::daemon {

/// The JSON document, compact (one line, no trailing newline).
std::string to_json(const StationStatus& status);

/// Reads a status document back: unknown keys are ignored, missing ones
/// keep their defaults, a wrong type for a known key is an error naming the
/// key ("status 'devices[0].slot': expected a string"), malformed JSON one
/// naming the byte offset ("JSON at byte 11: ..."), a document nested
/// deeper than 32 levels is refused; null numbers read as NaN (status_view
/// prints them as "-"). now_ns is read exactly.
std::optional<StationStatus> parse_status_json(std::string_view text, std::string& error);

}  // namespace demtrack::daemon
