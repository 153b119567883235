// `demtrack convert OLD.mcap NEW.mcap [--wall-clock NS]`: a recording of
// the older format (v1 layouts, CLOCK_MONOTONIC log times) rewritten in
// the current one (sim/recording/recording_convert.hpp: protobuf channels
// Foxglove and Lichtblick open, wall-clock log times), replaying to the
// same frames. NEW is created, never overwritten.
//
// Exit codes: 0 converted; 1 not converted (unreadable input, already in
// the current format, NEW exists or cannot be written; a partial NEW is
// removed); 130 interrupted (Ctrl-C or SIGTERM: NEW is a valid file with
// the messages converted by then).
#pragma once

#include <cstdint>
#include <iosfwd>
#include <optional>
#include <string>

namespace CLI {
class App;
}

namespace demtrack::daemon {

struct ConvertCommandOptions {
  std::string input;
  std::string output;
  /// CLOCK_REALTIME ns of the first message; nullopt: from the input's
  /// modification time (the wall clock of its last message).
  std::optional<std::int64_t> wall_clock_ns;
  bool progress = false;  ///< a progress bar on `err` (the CLI: when stderr is a terminal)
};

int run_convert(const ConvertCommandOptions& options, std::ostream& out, std::ostream& err);

void add_convert_command(CLI::App& app, int& exit_code);

}  // namespace demtrack::daemon
