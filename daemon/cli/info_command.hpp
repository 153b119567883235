// `demtrack info FILE`: what a recording holds — channels with schemas and
// message counts, time range, devices, attachments, metadata, chunk and
// compression statistics — and, for a damaged file, every problem the
// validating reader found with its byte offset (sim/mcap/mcap_reader.hpp).
//
// Constant memory at any length (a streaming reader): a finished recording
// is described from its summary and indexes without reading its chunks
// (an hour in well under a second); `--check` reads and checks every chunk
// as well (CRCs, message indexes against the messages, the data section's
// CRC). A file without summary or chunk indexes (a cut one) is always read
// whole.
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
  bool check = false;           ///< read and check every chunk, even of a finished file
};

/// Prints the report to `out`, diagnostics to `err`; returns the exit code.
int run_info(const InfoOptions& options, std::ostream& out, std::ostream& err);

/// Registers `info` on the `demtrack` app; its exit code goes to `exit_code`.
void add_info_command(CLI::App& app, int& exit_code);

}  // namespace demtrack::daemon
