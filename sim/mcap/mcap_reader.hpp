// Validating MCAP reader (https://mcap.dev/spec).
//
// Opening a file scans its whole data section once, record by record:
// magic, record lengths, every field's bounds, chunk decompression and
// chunk CRCs, attachment CRCs, the data-section CRC, message indexes
// against the messages they point at; then the footer, summary CRC,
// summary records, summary offsets, chunk indexes and statistics against
// what the scan found. Every problem becomes a ReadError with the byte
// offset of the record (or field) at fault; reading goes on where it can.
//
// Optional parts left out: a file with chunks but no summary, or a summary
// without Chunk Index records, is valid (the spec makes both optional, and
// the reference readers fall back to reading the data section): the scan
// finds the chunks, and a ReadWarning says so. A summary that indexes only
// some of the chunks is still bad_index: that is an index that lies.
//
// Truncated or damaged files: a record that does not fit in the file ends
// the scan ("truncated"), keeping everything before it, so a recording cut
// by SIGKILL or power loss yields all its complete chunks with or without
// a summary. A record with an impossible opcode or length inside the file
// starts a resynchronisation: the reader looks for the next offset where a
// record parses exactly (chunk, schema, channel, attachment with CRC,
// metadata) and continues there, so one damaged chunk loses only itself.
//
// Hostile files: lengths are never trusted. Nothing is allocated beyond
// what the file holds, except chunk decompression, which is capped by
// ReaderOptions::max_chunk_bytes (checked before allocating).
//
// Memory: open_file() maps the file (read-only, private) and lets the
// kernel drop the pages the scan has passed, so the file's size costs no
// resident memory (a pipe or other unmappable file is read into memory);
// the file must not shrink while a reader maps it. The scan keeps 24 bytes
// per message (its position) and the decompressed records of valid
// chunks up to ReaderOptions::retain_chunk_bytes in all, so iteration
// (replay) does not decompress them a second time. Chunks past that
// budget are decompressed again when their messages are due and dropped
// after their last one (without a second CRC check: the scan checked the
// same bytes, which the reader never changes). Deterministic; not
// thread-safe (the scan's own helper threads end before open() returns).
//
// Streaming (ReaderOptions::streaming, what the recording tools use): no
// per-message index at all, so a reader's memory does not grow with the
// recording. A file whose summary indexes its chunks is opened from the
// summary alone (footer, summary CRC, schemas, channels, chunk indexes,
// statistics; the data section's records outside chunks are read, the
// chunks are not), so opening takes milliseconds at any length; any other
// file (cut, no summary, no chunk indexes) is scanned as above, keeping
// per chunk only its ChunkInfo. Iteration (MessageStream,
// for_each_message) decompresses each chunk when the merge by log time
// reaches its start time and drops it after its last message, so only the
// chunks overlapping in time are held; the order is the same as the
// indexed reader's (log time, ties in file order). Damage found then (a
// chunk that does not decompress, fails its CRC or does not parse) is
// added to errors() as it is found: ok() is final only after a full pass.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "sim/mcap/mcap_format.hpp"

namespace demtrack::mcap {

enum class ReadErrorKind : std::uint8_t {
  io = 0,           ///< the file could not be opened or read
  bad_magic,        ///< leading or trailing magic wrong or missing
  truncated,        ///< the file ends inside a record (or before the footer)
  bad_record,       ///< a record's fields do not fit its length, or an invalid opcode/value
  bad_crc,          ///< chunk, attachment, data-section or summary CRC mismatch
  bad_chunk,        ///< chunk cannot be decompressed, or its size is wrong or too large
  unknown_channel,  ///< a message or index names a channel (or a channel a schema) never defined
  conflict,         ///< two records with one id differ
  bad_index,  ///< message index, chunk index, summary offset or statistics disagree with the data
};
inline constexpr std::size_t kReadErrorKindCount = 9;
std::string_view to_string(ReadErrorKind k);

struct ReadError {
  ReadErrorKind kind = ReadErrorKind::bad_record;
  std::uint64_t offset = 0;  ///< file offset of the record or field at fault
  std::string message;       ///< says what was expected and what was found
};

/// Valid files that leave out what the spec makes optional and what this
/// reader then has to make up for by scanning. Not damage: ok() stays true.
enum class ReadWarningKind : std::uint8_t {
  /// The footer names no summary section, and the file has chunks: they
  /// were found by the linear scan of the data section.
  no_summary = 0,
  /// A summary without any Chunk Index record, and the file has chunks:
  /// they were found by the linear scan of the data section.
  no_chunk_indexes,
};
inline constexpr std::size_t kReadWarningKindCount = 2;
std::string_view to_string(ReadWarningKind k);

struct ReadWarning {
  ReadWarningKind kind = ReadWarningKind::no_summary;
  std::uint64_t offset = 0;  ///< file offset of the footer or the summary
  std::string message;
};

struct ReaderOptions {
  bool validate_crcs = true;
  /// Largest uncompressed chunk accepted (bigger ones are bad_chunk and skipped).
  std::uint64_t max_chunk_bytes = 1ULL << 30;
  /// Errors kept in errors() (all are counted in error_count()).
  std::size_t max_errors_kept = 1000;
  /// Look for the next good record after a damaged one (see above).
  bool resync = true;
  /// Decompressed chunk records kept from the scan for iteration, bytes in
  /// all (0 = keep none: least memory, every chunk decompressed twice).
  /// The default keeps a long recording's reader small (a few chunks'
  /// worth); a short one is retained whole.
  std::uint64_t retain_chunk_bytes = 16ULL << 20;
  /// Threads that decompress and CRC-check chunks while the scan parses
  /// (this one included; 1 = this thread only). The scan's results do not
  /// depend on it (sim/mcap/mcap_chunk_prefetch.hpp). With 2 or more, a
  /// MessageStream also reads its chunks ahead on a helper thread
  /// (sim/mcap/mcap_chunk_read_ahead.hpp; the same messages). Capped by the
  /// machine's hardware threads.
  unsigned threads = 2;
  /// Constant memory (see above): no per-message index; opened from the
  /// summary when it indexes the chunks.
  bool streaming = false;
  /// With streaming: scan and check the whole data section even when the
  /// summary indexes it (`demtrack info --check`), still in constant memory.
  bool verify_data = false;
};

/// What the scan learned about one Chunk record.
struct ChunkInfo {
  std::uint64_t offset = 0;  ///< file offset of the record
  std::uint64_t length = 0;  ///< whole record, opcode and length included
  ChunkHeader header;
  bool valid = false;  ///< decompressed, CRC-checked and fully parsed
  std::uint64_t message_count = 0;
  std::map<std::uint16_t, std::uint64_t> message_index_offsets;  ///< as found after the chunk
  std::uint64_t message_index_length = 0;
  /// Streaming: message_index_offsets is left empty; this digest of it
  /// (FNV-1a over the (channel, offset) pairs in channel order) is kept.
  std::uint64_t message_index_digest = 0;
  /// The channels its message indexes name, as bits (channel_bit()), so a
  /// reader of some channels skips the chunks holding none of them
  /// (MessageStream's channel filter); kAnyChannel when the chunk has no
  /// message index (allowed: only its records tell) or its indexes were
  /// found to leave out a channel it holds.
  std::uint64_t channel_mask = kAnyChannel;
  static constexpr std::uint64_t kAnyChannel = ~std::uint64_t{0};
  /// Channel ids 0..62 have a bit each; all higher ids share bit 63.
  static constexpr std::uint64_t channel_bit(std::uint16_t id) {
    return std::uint64_t{1} << (id < 63 ? id : 63);
  }
};

/// One message handed to the iteration callback. `data` stays valid only
/// during the callback.
struct MessageRef {
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time = 0;
  std::uint64_t publish_time = 0;
  std::span<const std::uint8_t> data;
  const Channel* channel = nullptr;
  /// File offset of the enclosing chunk record, or of the message record
  /// itself when it is outside any chunk (`in_chunk` false).
  std::uint64_t record_offset = 0;
  bool in_chunk = false;
  /// Index of the enclosing chunk in Reader::chunks() (in_chunk only).
  std::size_t chunk = 0;
};

/// The summary section as stored (present only when the footer is intact).
/// A streaming reader leaves chunk_indexes empty (its chunks() hold them,
/// compactly) and counts them in chunk_index_count.
struct Summary {
  std::uint64_t summary_start = 0;
  std::vector<Schema> schemas;
  std::vector<Channel> channels;
  std::vector<ChunkIndex> chunk_indexes;
  std::vector<AttachmentIndex> attachment_indexes;
  std::vector<MetadataIndex> metadata_indexes;
  std::optional<Statistics> statistics;
  std::vector<SummaryOffset> summary_offsets;
  std::uint64_t chunk_index_count = 0;  ///< Chunk Index records read
};

struct AttachmentInfo {
  std::uint64_t offset = 0;
  std::uint64_t length = 0;
  Attachment attachment;
};

struct MetadataInfo {
  std::uint64_t offset = 0;
  std::uint64_t length = 0;
  Metadata metadata;
};

enum class Order : std::uint8_t {
  file = 0,      ///< as stored
  log_time = 1,  ///< by log_time; ties keep file order
};

class ChunkPrefetch;
class MessageStream;

class Reader {
 public:
  /// Scans `data`, which must outlive the reader (not copied).
  static Reader open(std::span<const std::uint8_t> data, ReaderOptions options = {});
  /// Reads the file into memory and scans it. An unreadable file gives a
  /// reader with one `io` error and nothing else.
  static Reader open_file(const std::string& path, ReaderOptions options = {});

  /// No error of any kind (streaming: of what was read so far).
  bool ok() const { return error_total_ == 0; }
  /// Streaming reader (ReaderOptions::streaming).
  bool streaming() const { return options_.streaming; }
  /// Opened from the summary without scanning the data section.
  bool opened_from_summary() const { return from_summary_; }
  /// False when nothing of the file could be used: it could not be read, or
  /// its leading magic is wrong and no record parsed (not MCAP at all).
  bool readable() const {
    return error_count(ReadErrorKind::io) == 0 &&
           !(error_count(ReadErrorKind::bad_magic) > 0 && valid_end_ == 0);
  }
  /// Footer, trailing magic and a summary whose CRC (if any) matched.
  bool has_summary() const { return summary_.has_value(); }
  bool data_end_found() const { return data_end_found_; }
  const std::vector<ReadError>& errors() const { return errors_; }
  std::uint64_t error_count() const { return error_total_; }
  std::uint64_t error_count(ReadErrorKind k) const {
    return error_counts_[static_cast<std::size_t>(k)];
  }
  /// The first error kept, formatted "kind at offset N: message" ("" if none).
  std::string first_error() const;
  /// Tolerated omissions (see ReadWarningKind); kept like errors, all counted.
  const std::vector<ReadWarning>& warnings() const { return warnings_; }
  std::uint64_t warning_count() const { return warning_total_; }
  std::uint64_t warning_count(ReadWarningKind k) const {
    return warning_counts_[static_cast<std::size_t>(k)];
  }

  const Header& header() const { return header_; }
  const std::map<std::uint16_t, Schema>& schemas() const { return schemas_; }
  const std::map<std::uint16_t, Channel>& channels() const { return channels_; }
  const std::vector<ChunkInfo>& chunks() const { return chunks_; }
  const std::vector<AttachmentInfo>& attachments() const { return attachments_; }
  const std::vector<MetadataInfo>& metadata() const { return metadata_; }
  const std::optional<Summary>& summary() const { return summary_; }
  /// Statistics computed from what the scan found (messages of valid chunks
  /// and outside chunks); opened from the summary: the summary's.
  const Statistics& scanned_statistics() const { return scanned_; }
  /// Messages not inside a chunk (other writers; never demtrack's recorder).
  std::uint64_t messages_outside_chunks() const;
  /// Offset just past the last record that was read completely.
  std::uint64_t valid_end() const { return valid_end_; }
  std::uint64_t file_size() const { return data_.size(); }

  /// Calls `fn` for every readable message in `order`; stops early when
  /// `fn` returns false. Returns the number of messages delivered.
  std::uint64_t for_each_message(Order order,
                                 const std::function<bool(const MessageRef&)>& fn) const;

  /// Convenience for tests and tools: every message, copied.
  std::vector<Message> read_all(Order order = Order::file) const;

  /// Calls `fn` for every message of chunk `i` of chunks(), in record
  /// order (decompressed for the call; damage is added to errors()).
  /// Returns the number delivered.
  std::uint64_t for_each_message_in_chunk(std::size_t i,
                                          const std::function<bool(const MessageRef&)>& fn) const;

  /// Decompresses and CRC-checks chunk `i` of chunks() into `out`.
  bool load_chunk(std::size_t i, std::vector<std::uint8_t>& out, std::string& error) const;
  /// The decompressed records of chunk i kept from the scan (see
  /// ReaderOptions::retain_chunk_bytes), or nullptr. A MessageRef's `data`
  /// of that chunk points into it, so a holder of the pointer may keep
  /// such views beyond the callback (and beyond the Reader).
  std::shared_ptr<const std::vector<std::uint8_t>> retained_chunk(std::size_t i) const;

 private:
  friend class MessageStream;
  friend class ChunkReadAhead;
  struct Located {  // 24 bytes: one per message of the file
    std::uint64_t log_time;
    std::uint64_t offset;  ///< message record offset in the chunk's records, or in the file
    std::uint32_t chunk;   ///< index into chunks_, or kNoChunk
    std::uint16_t channel_id;
    std::uint16_t pad;
  };
  static constexpr std::uint32_t kNoChunk = 0xFFFFFFFFU;

  Reader() = default;
  void scan();
  bool scan_record(std::uint64_t pos, std::uint8_t op, std::span<const std::uint8_t> content);
  void scan_chunk(std::uint64_t pos, std::uint64_t length, std::span<const std::uint8_t> content);
  void scan_message_index(std::uint64_t pos, std::uint64_t length,
                          std::span<const std::uint8_t> content);
  void finish_chunk_indexes();
  void add_schema(std::uint64_t pos, Schema s);
  void add_channel(std::uint64_t pos, Channel c);
  bool add_message_ref(std::uint64_t pos, std::uint16_t channel_id, std::uint64_t log_time,
                       std::uint32_t chunk, std::uint64_t offset);
  std::optional<std::uint64_t> resync_from(std::uint64_t pos) const;
  void read_summary();
  void check_summary();
  /// Streaming: opens from the summary and its chunk indexes; false (and
  /// nothing changed) when the file has none to open from.
  bool open_from_summary();
  /// Streaming: the records outside the indexed chunks, [from, to).
  void read_between_chunks(std::uint64_t from, std::uint64_t to);
  void error(ReadErrorKind kind, std::uint64_t offset, std::string message) const;
  void warning(ReadWarningKind kind, std::uint64_t offset, std::string message);
  /// Lets the kernel drop a mapped file's pages before `pos` (see open_file).
  void release_before(std::uint64_t pos) const;
  /// Mapped files: the data-section CRC over [0, end), extended as the
  /// scan goes (end only grows).
  std::uint32_t crc_to(std::uint64_t end);
  /// The same for the pages touching [offset, offset + length) (rounded outwards).
  void release_range(std::uint64_t offset, std::uint64_t length) const;
  /// load_chunk's work; check_crc false skips the CRC (chunks the scan
  /// already checked).
  bool decompress_chunk(std::size_t i, std::vector<std::uint8_t>& out, std::string& error,
                        bool check_crc) const;
  /// The same with the caller's buffer for the stored bytes: touches
  /// nothing mutable of the reader (release_range's madvise aside), so
  /// another thread may call it during an iteration (ChunkReadAhead).
  bool decompress_chunk(std::size_t i, std::vector<std::uint8_t>& stored_scratch,
                        std::vector<std::uint8_t>& out, std::string& error, bool check_crc) const;

  /// What data_ points into when the reader owns it (a mapping or a copy).
  std::shared_ptr<const void> owned_;
  std::span<const std::uint8_t> data_;
  bool mapped_ = false;  ///< data_ is a file mapping
  int fd_ = -1;          ///< streaming: the mapped file, open (owned_ closes it); chunks are pread
  mutable std::vector<std::uint8_t> chunk_read_;  ///< a chunk as stored, read with pread
  mutable std::uint64_t released_ = 0;            ///< mapping pages before this were released
  std::uint64_t crc_end_ = 0;                     ///< mapped: data CRC computed over [0, crc_end_)
  std::uint32_t crc_value_ = 0;
  ReaderOptions options_;

  // Mutable: a streaming reader finds damage while iterating.
  mutable std::vector<ReadError> errors_;
  mutable std::array<std::uint64_t, kReadErrorKindCount> error_counts_{};
  mutable std::uint64_t error_total_ = 0;
  std::vector<ReadWarning> warnings_;
  std::array<std::uint64_t, kReadWarningKindCount> warning_counts_{};
  std::uint64_t warning_total_ = 0;

  Header header_;
  std::map<std::uint16_t, Schema> schemas_;
  std::map<std::uint16_t, Channel> channels_;
  std::vector<ChunkInfo> chunks_;
  std::vector<AttachmentInfo> attachments_;
  std::vector<MetadataInfo> metadata_;
  std::optional<Summary> summary_;
  Statistics scanned_;
  std::vector<Located> messages_;  ///< file order
  std::uint64_t valid_end_ = 0;
  bool data_end_found_ = false;
  bool footer_without_data_end_ = false;
  std::uint64_t data_end_next_ = 0;        ///< offset after the DataEnd record
  std::optional<std::size_t> last_chunk_;  ///< chunk that message indexes now follow
  std::vector<std::pair<std::size_t, std::size_t>>
      chunk_messages_;                     ///< per chunk: range in messages_
  std::vector<std::uint8_t> scan_buffer_;  ///< the scan's decompressed chunk, reused
  bool from_summary_ = false;              ///< streaming, opened from the summary
  bool data_scanned_ = false;              ///< the scan read (and CRC-checked) the chunks
  /// Streaming: the chunk being scanned's messages (its message indexes
  /// are checked against them), and the summary's chunk indexes, compact.
  std::vector<Located> chunk_scratch_;
  std::vector<ChunkInfo> summary_chunks_;
  /// Chunks whose damage iteration has reported (once each, however often read).
  mutable std::set<std::size_t> chunk_errors_reported_;
  ChunkPrefetch* prefetch_ = nullptr;  ///< during scan() only
  /// Per chunk: its decompressed records when retained (else null).
  std::vector<std::shared_ptr<const std::vector<std::uint8_t>>> retained_;
  std::uint64_t retained_bytes_ = 0;
};

}  // namespace demtrack::mcap
