// Chunked, indexed MCAP writer (https://mcap.dev/spec).
//
// Layout it produces:
//   magic Header
//   { Schema | Channel | Attachment | Metadata }   written the moment they are added
//   { Chunk MessageIndex* }                         one per closed chunk
//   DataEnd(data section CRC)
//   Schema* Channel* ChunkIndex* AttachmentIndex* MetadataIndex* Statistics   (summary)
//   SummaryOffset*  Footer(summary CRC)  magic
//
// Chunk groups. Each channel belongs to a chunk group (add_channel; 0 by
// default), and each group collects its messages in a chunk of its own,
// so a chunk holds the channels of one group only: a reader that wants
// some channels (replay: the raw packets) finds the chunks holding them
// in the chunk indexes' message_index_offsets and never decompresses the
// others. The groups' chunks overlap in log time, as MCAP allows;
// readers merge them by log time. With one group (every channel in 0)
// the file is what a single open chunk gives.
//
// Crash safety and flush policy. Messages collect in an in-memory chunk
// per group. A chunk is closed when its uncompressed records reach
// `WriterOptions::chunk_size` or when it has been open for
// `max_chunk_age_ns` of caller time (the caller passes CLOCK_MONOTONIC
// `now_ns` to write_message() and poll(), so the bound is testable). A
// closed chunk and its message indexes go to the file in one write(2)
// (no user-space buffering), so once it returns they survive SIGKILL of
// this process; with `SyncPolicy::every_chunk` an fdatasync(2) follows,
// so they also survive power loss. Schema, Channel, Attachment and
// Metadata records are written (and synced the same way) when added, so
// every complete chunk on disk has its channels before it. A file cut
// anywhere is readable up to its last complete chunk (see mcap_reader.hpp
// and mcap_recover.hpp).
//
// Errors. A failed write (ENOSPC, EIO, ...) is reported with errno and the
// file offset; the writer tries to truncate the file back to the end of
// the last complete record and then refuses further writes, so what is on
// disk stays a clean, recoverable prefix. Nothing else in the process is
// affected. Invalid calls (unknown channel, oversized fields) are rejected
// and counted without stopping the writer.
//
// Deterministic: the same calls with the same arguments give a
// byte-identical file. Not thread-safe: one writer, one thread.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "sim/mcap/mcap_compression.hpp"
#include "sim/mcap/mcap_format.hpp"

namespace demtrack::mcap {

/// Where the writer's bytes go. Implementations return 0 or an errno value.
class Output {
 public:
  virtual ~Output() = default;
  /// Writes every byte or fails (partial writes are retried internally).
  virtual int write(std::span<const std::uint8_t> bytes) = 0;
  /// Makes what was written durable (fdatasync for files).
  virtual int sync() { return 0; }
  /// Shrinks the output to `size` bytes (drops a partial tail after a
  /// failed write). ENOTSUP where impossible (pipes, character devices).
  virtual int truncate(std::uint64_t size) = 0;
};

/// "No such file or directory (ENOENT)": the OS's text and errno's name,
/// what every open and write failure reports.
std::string errno_text(int e);

/// How FileOutput::open treats what is already at the path.
enum class OpenMode : std::uint8_t {
  /// O_CREAT | O_TRUNC: an existing file is replaced (generated files).
  replace = 0,
  /// A regular file must not exist yet (O_EXCL: never truncates what is
  /// there; EEXIST otherwise). An existing FIFO or character device is
  /// opened for writing as it is (there is nothing to truncate). A new
  /// file is held with flock(LOCK_EX) while open, so a reader can tell a
  /// recording in progress (file_in_use()) from one cut by a crash.
  create_new = 1,
};

/// True when another open file description holds the flock of a
/// create_new FileOutput on `path` (a recording being written).
bool file_in_use(const std::string& path);

/// A file opened with open(2) (mode 0644).
class FileOutput final : public Output {
 public:
  /// Opens `path`; on failure returns nullptr and sets `error` (with
  /// errno_text()); `sys_errno`, when given, receives the errno.
  static std::unique_ptr<FileOutput> open(const std::string& path, std::string& error,
                                          OpenMode mode = OpenMode::replace,
                                          int* sys_errno = nullptr);
  ~FileOutput() override;
  FileOutput(const FileOutput&) = delete;
  FileOutput& operator=(const FileOutput&) = delete;
  int write(std::span<const std::uint8_t> bytes) override;
  int sync() override;
  int truncate(std::uint64_t size) override;

 private:
  explicit FileOutput(int fd) : fd_(fd) {}
  int fd_;
};

/// In-memory output, for tests, benchmarks and the fuzz corpus. With a
/// `capacity`, writes past it fail with ENOSPC after storing what fits
/// (a full disk, deterministically).
class MemoryOutput final : public Output {
 public:
  explicit MemoryOutput(std::uint64_t capacity = UINT64_MAX) : capacity_(capacity) {}
  int write(std::span<const std::uint8_t> bytes) override;
  int truncate(std::uint64_t size) override;
  const std::vector<std::uint8_t>& bytes() const { return bytes_; }
  std::vector<std::uint8_t> take() { return std::move(bytes_); }
  /// Number of sync() calls seen (tests check the policy).
  int syncs() const { return syncs_; }
  int sync() override {
    ++syncs_;
    return 0;
  }

 private:
  std::vector<std::uint8_t> bytes_;
  std::uint64_t capacity_;
  int syncs_ = 0;
};

enum class SyncPolicy : std::uint8_t {
  none = 0,         ///< write(2) only: safe against process death, not power loss
  every_chunk = 1,  ///< fdatasync after every closed chunk and every added record
};

struct WriterOptions {
  std::string profile;  ///< Header profile ("" = none)
  std::string library = "demtrack-mcap 0.1";
  Compression compression = Compression::zstd;
  int compression_level = 0;                    ///< 0 = library default (zstd 3, lz4 fast)
  std::uint64_t chunk_size = 512ULL * 1024;     ///< close a chunk at this many uncompressed bytes
  std::int64_t max_chunk_age_ns = 100'000'000;  ///< close a chunk open this long (caller time), ns
  SyncPolicy sync = SyncPolicy::none;
};

/// What went wrong, where. `sys_errno` is 0 for non-I/O errors.
struct WriteError {
  int sys_errno = 0;
  std::uint64_t offset = 0;  ///< file offset of the failed write
  std::string message;
};

class Writer {
 public:
  /// Starts a file on `out`: writes the magic and Header immediately.
  /// Check ok() afterwards (the very first write may fail).
  Writer(std::unique_ptr<Output> out, WriterOptions options);
  /// The same on an output the caller owns (it must outlive the writer).
  Writer(Output& out, WriterOptions options);
  /// Convenience: a writer on FileOutput::open(path). Never null; on an
  /// open failure the writer is failed() with the reason in error().
  static std::unique_ptr<Writer> open_file(const std::string& path, WriterOptions options);
  /// For a writer made without output (the open failed): the reason, so
  /// error() tells it instead of "no output".
  void set_open_error(std::string message, int sys_errno);
  /// Closes (writes the summary) if close() was not called.
  ~Writer();
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  /// Registers a schema; returns its id (1, 2, ...) or 0 on error.
  std::uint16_t add_schema(std::string_view name, std::string_view encoding,
                           std::span<const std::uint8_t> data);
  std::uint16_t add_schema(std::string_view name, std::string_view encoding, std::string_view text);
  /// Registers a channel on `schema_id` (0 = none); returns its id
  /// (1, 2, ...) or 0 on error (unknown schema, writer failed, a
  /// `chunk_group` of kMaxChunkGroups or more). Its messages go to the
  /// open chunk of `chunk_group` (see "Chunk groups" above).
  std::uint16_t add_channel(std::uint16_t schema_id, std::string_view topic,
                            std::string_view message_encoding, const StringMap& metadata = {},
                            std::uint8_t chunk_group = 0);
  static constexpr std::uint8_t kMaxChunkGroups = 8;

  /// Appends one message to the open chunk. `log_time`/`publish_time` in
  /// ns; `now_ns` is the caller's CLOCK_MONOTONIC now for the chunk time
  /// bound. False if rejected (unknown channel) or the writer failed.
  bool write_message(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time,
                     std::uint64_t publish_time, std::span<const std::uint8_t> data,
                     std::int64_t now_ns);
  /// Closes each open chunk older than max_chunk_age_ns at `now_ns`
  /// (in group order).
  bool poll(std::int64_t now_ns);
  /// Closes the open chunks now (those holding anything, in group order).
  bool flush();

  /// Writes an attachment record (with CRC) outside any chunk, now.
  bool write_attachment(const Attachment& a);
  /// Writes a metadata record outside any chunk, now.
  bool write_metadata(const Metadata& m);

  /// Closes the last chunk and writes DataEnd, summary, summary offsets,
  /// footer and magic. Idempotent. False if the file could not be finished.
  bool close();

  bool ok() const { return !failed_; }
  bool failed() const { return failed_; }
  bool closed() const { return closed_; }
  /// The I/O error that stopped the writer, or the last rejected call.
  const WriteError& error() const { return error_; }
  /// Calls rejected for bad arguments (the writer went on).
  std::uint64_t rejected() const { return rejected_; }
  /// Bytes handed to the output so far (the file size when ok()).
  std::uint64_t bytes_written() const { return offset_; }
  const Statistics& statistics() const { return stats_; }
  /// The chunks closed so far, as the summary will index them (decoded
  /// from the records kept for it: a copy).
  std::vector<ChunkIndex> chunk_indexes() const;
  /// Uncompressed record bytes in the open chunks (all groups).
  std::uint64_t open_chunk_bytes() const;

 private:
  /// The chunk a group is filling.
  struct OpenChunk {
    std::vector<std::uint8_t> records;
    std::map<std::uint16_t, std::vector<MessageIndexEntry>> index_entries;
    std::uint64_t start_time = 0;
    std::uint64_t end_time = 0;
    std::int64_t opened_ns = 0;
  };

  bool emit(const std::vector<std::uint8_t>& bytes, bool sync_after);
  bool reject(std::string message);
  bool close_chunk(OpenChunk& chunk);
  bool close_chunk_if_old(OpenChunk& chunk, std::int64_t now_ns);
  bool close_all_chunks();

  void start();

  std::unique_ptr<Output> owned_;
  Output* out_ = nullptr;
  WriterOptions options_;
  Compressor compressor_;
  bool failed_ = false;
  bool closed_ = false;
  WriteError error_;
  std::uint64_t rejected_ = 0;
  std::uint64_t offset_ = 0;
  std::uint32_t data_crc_ = 0;

  std::vector<Schema> schemas_;
  std::vector<Channel> channels_;
  std::vector<std::uint8_t> chunk_index_records_;  ///< encoded Chunk Index records
  std::vector<AttachmentIndex> attachment_indexes_;
  std::vector<MetadataIndex> metadata_indexes_;
  Statistics stats_;

  // The open chunks, by group (as many as the highest group used), and
  // each channel's group (by id - 1).
  std::vector<OpenChunk> open_chunks_;
  std::vector<std::uint8_t> group_of_channel_;
  // Scratch buffers reused across chunks.
  std::vector<std::uint8_t> compressed_;
  std::vector<std::uint8_t> record_buf_;
};

}  // namespace demtrack::mcap
