// Rebuilds a valid, indexed MCAP file from a truncated or damaged one
// (what `demtrack recover` runs). Every complete, CRC-valid chunk keeps its
// messages (bit-identical data, sequence and times) and its boundaries;
// messages outside chunks, attachments with a good CRC and metadata are
// kept in file order. Damaged or cut chunks are dropped and reported. The
// output gets fresh message indexes, chunk indexes, statistics, summary
// and CRCs from the Writer.
//
// Channel and schema ids: kept when the input numbers them 1, 2, ... in
// order of appearance (demtrack's writer does); otherwise renumbered in
// that order (RecoverReport::ids_renumbered).
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "sim/mcap/mcap_reader.hpp"
#include "sim/mcap/mcap_writer.hpp"

namespace demtrack::mcap {

struct RecoverOptions {
  /// Compression of the rebuilt chunks; unset = that of the first chunk read.
  std::optional<Compression> compression;
  ReaderOptions reader;
  /// Called at every chunk with the input offset reached and the input's
  /// size (may be empty); returning false stops the recovery there (the
  /// output is finished with what was written: RecoverReport::stopped).
  std::function<bool(std::uint64_t offset, std::uint64_t size)> progress;
};

struct RecoverReport {
  bool ok = false;             ///< the output was written and closed
  std::string error;           ///< why not, when !ok
  std::uint64_t messages = 0;  ///< messages written
  std::uint64_t chunks_kept = 0;
  std::uint64_t chunks_dropped = 0;
  std::uint64_t attachments = 0;
  std::uint64_t metadata = 0;
  bool ids_renumbered = false;
  bool input_had_summary = false;
  bool stopped = false;                 ///< options.progress asked to stop before the end
  std::vector<ReadError> input_errors;  ///< what the reader found in the input
};

/// What the two ends of a file say, read without loading it: whether it
/// starts as MCAP, its Header's profile, and whether it ends with a footer
/// and the closing magic (a writer that was killed leaves neither).
struct FileEnds {
  bool readable = false;  ///< the file could be opened and read
  std::string error;      ///< why not (errno_text)
  bool mcap = false;      ///< starts with the magic and a Header record
  std::string profile;    ///< the Header's profile
  bool finished = false;  ///< ends with Footer + magic
  std::uint64_t size = 0;
};
FileEnds inspect_file_ends(const std::string& path);

/// Rebuilds from an already opened reader into `out`.
RecoverReport recover(const Reader& in, Output& out, const RecoverOptions& options = {});
/// Rebuilds file `in_path` into `out_path` (which must differ and must
/// not exist: recovery never overwrites a file).
RecoverReport recover_file(const std::string& in_path, const std::string& out_path,
                           const RecoverOptions& options = {});

}  // namespace demtrack::mcap
