// Converts a recording of the older format (demtrack-recording-v1: log
// times CLOCK_MONOTONIC, v1 binary layouts, JSON /events and /tf) into the
// current one (recording.hpp: protobuf, wall-clock log times), through
// the Recorder, so the result has exactly the channels, schemas and
// metadata a new session has. Packets, events, attachments and the
// pipeline metadata are carried over unchanged, so the converted file
// replays to the same frames. /agent/bones and /agent/root_pose are
// rebuilt from /tf.
//
// The wall clock: a v1 file never read it. Unless the caller gives the
// CLOCK_REALTIME of the first message, the file's modification time is
// taken as the wall clock of its last message (when the recorder closed
// it); "demtrack.clock" then says "source": "estimated from the file's
// modification time".
//
// Streams the input (message by message, in file order): memory does
// not grow with the recording's length.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "sim/mcap/mcap_reader.hpp"
#include "sim/mcap/mcap_writer.hpp"

namespace demtrack::mcap {

struct ConvertOptions {
  /// CLOCK_REALTIME ns of the input's first message; nullopt: estimated
  /// from `input_mtime_ns`.
  std::optional<std::int64_t> first_message_wall_ns;
  std::int64_t input_mtime_ns = 0;  ///< the input file's modification time, CLOCK_REALTIME ns
  /// Called after each message with the count so far; false stops the
  /// conversion (the output is then closed, valid, with what was written).
  std::function<bool(std::uint64_t messages_done)> progress;
};

struct ConvertReport {
  bool ok = false;
  bool stopped = false;           ///< progress() asked to stop
  std::string error;              ///< why not ok
  std::uint64_t messages = 0;     ///< messages written
  std::uint64_t bones = 0;        ///< of them, /agent/bones and /agent/root_pose rebuilt from /tf
  std::uint64_t undecodable = 0;  ///< input messages that did not decode, left out
  std::uint64_t skipped_channels = 0;  ///< channels of unknown kind, left out
  std::string first_problem;           ///< the first undecodable message or skipped channel
  std::int64_t offset_ns = 0;          ///< the clock mapping used (log = monotonic + offset)
  bool estimated_clock = false;
};

/// Writes `in` to `out` in the current format. Refuses (ok false) an
/// input already in the current format.
ConvertReport convert_recording(const Reader& in, std::unique_ptr<Output> out,
                                const ConvertOptions& options);

}  // namespace demtrack::mcap
