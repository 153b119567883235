// `demtrack info FILE`: what a recording holds — channels with schemas and
// message counts, time range, devices, attachments, metadata, chunk and
// compression statistics — and, for a damaged file, every problem the
// validating reader found with its byte offset (sim/mcap/mcap_reader.hpp).
//
// Exit codes: 0 the file is intact; 1 it cannot be read at all (missing,
// unreadable, not MCAP); 2 it is damaged or truncated (what could be read
// is listed, then the errors).
#pragma once

#include <iosfwd>
#include <string>

namespace CLI {
class App;
}

namespace demtrack::daemon {

struct InfoOptions {
  std::string input;
  std::size_t max_errors = 20;  ///< errors listed (all are counted)
};

/// Prints the report to `out`, diagnostics to `err`; returns the exit code.
int run_info(const InfoOptions& options, std::ostream& out, std::ostream& err);

/// Registers `info` on the `demtrack` app; its exit code goes to `exit_code`.
void add_info_command(CLI::App& app, int& exit_code);

}  // namespace demtrack::daemon
