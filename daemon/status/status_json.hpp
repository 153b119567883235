// StationStatus as one JSON document: what the status socket serves
// (daemon/status/status_server.hpp) and `demtrack status --json` prints.
//
// Shape: an object whose keys are StationStatus's field names (snake_case,
// as in daemon/status/station_status.hpp), nested objects for recording and
// calibration, arrays for devices and outputs, and "sides" as an object
// {"left": {...}, "right": {...}}. Units are in the key names where they
// matter (uptime_s, latency_ms, pipeline_latency_p50_us, now_ns: CLOCK_MONOTONIC).
// Non-finite numbers are written as null, so the document is always valid
// JSON; strings are escaped per RFC 8259 (control characters as \u00XX,
// invalid UTF-8 bytes replaced by U+FFFD).
#pragma once

#include <optional>
#include <string>
#include <string_view>

#include "daemon/status/station_status.hpp"

namespace demtrack::daemon {

/// The JSON document, compact (one line, no trailing newline).
std::string to_json(const StationStatus& status);

/// Reads a status document back (daemon/status/status_json_parse.cpp): unknown
/// keys are ignored, missing ones keep their defaults, a wrong type for a
/// known key or malformed JSON is an error naming the key or byte offset;
/// null numbers read as NaN (status_view prints them as "-"). now_ns is
/// exact up to 2^53 ns (JSON numbers are doubles).
std::optional<StationStatus> parse_status_json(std::string_view text, std::string& error);

/// `s` as a JSON string literal, quotes included.
std::string json_string(std::string_view s);

/// A double as JSON: shortest round-trip form, null when not finite.
std::string json_number(double v);

}  // namespace demtrack::daemon
