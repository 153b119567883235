#include "sim/mcap/mcap_reader.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstring>
#include <system_error>
#include <thread>

#include "sim/mcap/mcap_bytes.hpp"
#include "sim/mcap/mcap_chunk_prefetch.hpp"
#include "sim/mcap/mcap_compression.hpp"
#include "sim/mcap/mcap_message_stream.hpp"
#include "sim/mcap/mcap_records.hpp"
#include "sim/mcap/mcap_writer.hpp"

namespace demtrack::mcap {

using View = std::span<const std::uint8_t>;

std::string_view to_string(ReadErrorKind k) {
  switch (k) {
    case ReadErrorKind::io: return "io";
    case ReadErrorKind::bad_magic: return "bad_magic";
    case ReadErrorKind::truncated: return "truncated";
    case ReadErrorKind::bad_record: return "bad_record";
    case ReadErrorKind::bad_crc: return "bad_crc";
    case ReadErrorKind::bad_chunk: return "bad_chunk";
    case ReadErrorKind::unknown_channel: return "unknown_channel";
    case ReadErrorKind::conflict: return "conflict";
    case ReadErrorKind::bad_index: return "bad_index";
  }
  return "unknown";
}

std::string_view to_string(ReadWarningKind k) {
  switch (k) {
    case ReadWarningKind::no_summary: return "no_summary";
    case ReadWarningKind::no_chunk_indexes: return "no_chunk_indexes";
  }
  return "unknown";
}

namespace {

std::string hex32(std::uint32_t v) {
  static const char* digits = "0123456789abcdef";
  std::string s = "0x00000000";
  for (int i = 0; i < 8; ++i) s[static_cast<std::size_t>(9 - i)] = digits[(v >> (4 * i)) & 0xF];
  return s;
}

std::string opname(std::uint8_t op) {
  const auto n = to_string(static_cast<Opcode>(op));
  if (n != "unknown") return std::string(n);
  return "opcode " + std::to_string(op);
}

// FNV-1a over a chunk's (channel, message index offset) pairs in channel
// order: what a streaming reader keeps of them (ChunkInfo).
std::uint64_t message_index_digest(const std::map<std::uint16_t, std::uint64_t>& offsets) {
  std::uint64_t h = 14695981039346656037ULL;
  const auto mix = [&](std::uint64_t v, int bytes) {
    for (int i = 0; i < bytes; ++i) {
      h ^= (v >> (8 * i)) & 0xFFU;
      h *= 1099511628211ULL;
    }
  };
  for (const auto& [channel, offset] : offsets) {
    mix(channel, 2);
    mix(offset, 8);
  }
  return h;
}

// The bits of the channels a chunk's message indexes name (ChunkInfo::channel_mask).
std::uint64_t channel_mask_of(const std::map<std::uint16_t, std::uint64_t>& offsets) {
  if (offsets.empty()) return ChunkInfo::kAnyChannel;
  std::uint64_t mask = 0;
  for (const auto& entry : offsets) mask |= ChunkInfo::channel_bit(entry.first);
  return mask;
}

// A summary's Chunk Index as a streaming reader keeps it.
ChunkInfo chunk_info_of(const ChunkIndex& x) {
  ChunkInfo c;
  c.offset = x.chunk_start_offset;
  c.length = x.chunk_length;
  c.header.message_start_time = x.message_start_time;
  c.header.message_end_time = x.message_end_time;
  c.header.uncompressed_size = x.uncompressed_size;
  c.header.compression = x.compression;
  c.header.compressed_size = x.compressed_size;
  c.valid = true;  // until reading it says otherwise
  c.message_index_length = x.message_index_length;
  c.message_index_digest = message_index_digest(x.message_index_offsets);
  c.channel_mask = channel_mask_of(x.message_index_offsets);
  return c;
}

bool is_magic(View data, std::uint64_t at) {
  if (at > data.size() || data.size() - at < kMagic.size()) return false;
  return std::equal(kMagic.begin(), kMagic.end(), data.begin() + static_cast<std::ptrdiff_t>(at));
}

// Exact-size checks used to resynchronise: true only if `content` is
// exactly one well-formed record of that opcode (no trailing bytes), which
// random bytes after a damaged region almost never are.
bool exact_record(std::uint8_t op, View content, bool validate_crcs) {
  switch (static_cast<Opcode>(op)) {
    case Opcode::chunk: {
      records::ChunkRecord c;
      return records::decode_exact(content, c) &&
             (c.compression.empty() || c.compression == "zstd" || c.compression == "lz4");
    }
    case Opcode::schema: {
      Schema s;
      return records::decode_exact(content, s) && s.id != 0;
    }
    case Opcode::channel: {
      Channel c;
      return records::decode_exact(content, c);
    }
    case Opcode::metadata: {
      Metadata m;
      return records::decode_exact(content, m);
    }
    case Opcode::attachment: {
      records::AttachmentRecord a;
      return records::decode_exact(content, a) && a.stored_crc != 0 &&
             (!validate_crcs || a.stored_crc == a.computed_crc);
    }
    default: return false;
  }
}

}  // namespace

// ---------------------------------------------------------------- opening

namespace {
// A mapped file's pages are released behind the scan in steps of this
// many bytes, this far behind it (the summary at the end is read later).
constexpr std::uint64_t kReleaseStep = 8ULL << 20;
constexpr std::uint64_t kReleaseLag = 4ULL << 20;
// A streaming reader's summary pages are released behind its parse in
// steps of this many bytes.
constexpr std::uint64_t kSummaryReleaseStep = 1ULL << 20;
}  // namespace

Reader Reader::open(std::span<const std::uint8_t> data, ReaderOptions options) {
  Reader r;
  r.data_ = data;
  r.options_ = options;
  r.scan();
  return r;
}

namespace {

// A read-only private mapping of a whole file: the kernel pages it in as
// it is read and may drop what the scan passed (Reader::scan advises so),
// so a long recording costs no memory of its size.
struct FileMapping {
  void* base = nullptr;
  std::size_t size = 0;
  int fd = -1;  ///< kept open by a streaming reader, which reads chunks with pread
  FileMapping(void* b, std::size_t n, int f) : base(b), size(n), fd(f) {}
  FileMapping(const FileMapping&) = delete;
  FileMapping& operator=(const FileMapping&) = delete;
  ~FileMapping() {
    ::munmap(base, size);
    if (fd >= 0) ::close(fd);
  }
};

// pread until `n` bytes are read; false with errno set on failure.
bool read_at(int fd, std::uint8_t* out, std::size_t n, std::uint64_t offset) {
  while (n > 0) {
    const ssize_t got = ::pread(fd, out, n, static_cast<off_t>(offset));
    if (got < 0 && errno == EINTR) continue;
    if (got <= 0) {
      if (got == 0) errno = EIO;  // the file shrank
      return false;
    }
    out += got;
    n -= static_cast<std::size_t>(got);
    offset += static_cast<std::uint64_t>(got);
  }
  return true;
}

}  // namespace

Reader Reader::open_file(const std::string& path, ReaderOptions options) {
  Reader r;
  r.options_ = options;
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    r.error(ReadErrorKind::io, 0, "cannot open " + path + ": " + errno_text(errno));
    return r;
  }
  struct stat st {};
  if (::fstat(fd, &st) == 0 && S_ISREG(st.st_mode) && st.st_size > 0) {
    const auto size = static_cast<std::size_t>(st.st_size);
    void* base = ::mmap(nullptr, size, PROT_READ, MAP_PRIVATE, fd, 0);
    if (base != MAP_FAILED) {
      // Streaming: chunks are read with pread into one buffer rather than
      // through the mapping, whose pages the kernel does not reliably
      // drop (large folios), so the mapping serves the summary and the
      // records between chunks only.
      if (options.streaming) {
        (void)::posix_fadvise(fd, 0, 0, POSIX_FADV_SEQUENTIAL);
        r.fd_ = fd;
      } else {
        ::close(fd);
        (void)::madvise(base, size, MADV_SEQUENTIAL);
      }
      auto mapping = std::make_shared<const FileMapping>(base, size, r.fd_);
      r.data_ = std::span<const std::uint8_t>(static_cast<const std::uint8_t*>(base), size);
      r.owned_ = mapping;
      r.mapped_ = true;
      r.scan();
      return r;
    }
  }
  // Not a regular file (a pipe), empty, or not mappable: read it into memory.
  auto buf = std::make_shared<std::vector<std::uint8_t>>();
  std::string failure;
  std::array<std::uint8_t, 1 << 16> block{};
  for (;;) {
    const ssize_t n = ::read(fd, block.data(), block.size());
    if (n < 0) {
      if (errno == EINTR) continue;
      failure = "cannot read " + path + ": " + errno_text(errno);
      break;
    }
    if (n == 0) break;
    buf->insert(buf->end(), block.begin(), block.begin() + n);
  }
  ::close(fd);
  if (!failure.empty()) {
    r.error(ReadErrorKind::io, 0, failure);
    return r;
  }
  r.owned_ = buf;
  r.data_ = *buf;
  r.scan();
  return r;
}

std::uint32_t Reader::crc_to(std::uint64_t end) {
  if (end > crc_end_ && end <= data_.size()) {
    crc_value_ =
        crc32(crc_value_, data_.data() + crc_end_, static_cast<std::size_t>(end - crc_end_));
    crc_end_ = end;
  }
  return crc_value_;
}

void Reader::release_range(std::uint64_t offset, std::uint64_t length) const {
  if (!mapped_ || offset >= data_.size()) return;
  const auto page = static_cast<std::uint64_t>(::sysconf(_SC_PAGESIZE));
  // Rounded outwards: the pages a chunk shares with its neighbours (and
  // its message indexes) go too, or a long file would leave one or two
  // pages resident per chunk. A neighbour read later faults its page in
  // again from the page cache.
  const std::uint64_t first = offset / page * page;
  const std::uint64_t end =
      std::min<std::uint64_t>((offset + length + page - 1) / page * page, data_.size());
  if (end <= first) return;
  auto* base = const_cast<std::uint8_t*>(
      data_.data());  // NOLINT(cppcoreguidelines-pro-type-const-cast): madvise takes void*
  (void)::madvise(base + first, static_cast<std::size_t>(end - first), MADV_DONTNEED);
}

void Reader::release_before(std::uint64_t pos) const {
  // Pages behind the scan (and behind the chunks prefetched ahead of it)
  // are not needed again soon; dropping them keeps the resident set small.
  // A later read of them pages them in again from the file.
  if (!mapped_ || data_.empty()) return;
  const auto page = static_cast<std::uint64_t>(::sysconf(_SC_PAGESIZE));
  const std::uint64_t end = pos / page * page;
  if (end <= released_) return;
  auto* base = const_cast<std::uint8_t*>(
      data_.data());  // NOLINT(cppcoreguidelines-pro-type-const-cast): madvise takes void*
  (void)::madvise(base + released_, static_cast<std::size_t>(end - released_), MADV_DONTNEED);
  released_ = end;
}

std::string Reader::first_error() const {
  if (errors_.empty()) return "";
  const auto& e = errors_.front();
  return std::string(to_string(e.kind)) + " at offset " + std::to_string(e.offset) + ": " +
         e.message;
}

void Reader::error(ReadErrorKind kind, std::uint64_t offset, std::string message) const {
  ++error_total_;
  ++error_counts_[static_cast<std::size_t>(kind)];
  if (errors_.size() < options_.max_errors_kept)
    errors_.push_back({kind, offset, std::move(message)});
}

void Reader::warning(ReadWarningKind kind, std::uint64_t offset, std::string message) {
  ++warning_total_;
  ++warning_counts_[static_cast<std::size_t>(kind)];
  if (warnings_.size() < options_.max_errors_kept)
    warnings_.push_back({kind, offset, std::move(message)});
}

// ---------------------------------------------------------------- data section

void Reader::scan() {
  if (!is_magic(data_, 0)) {
    error(ReadErrorKind::bad_magic, 0,
          data_.size() < kMagic.size()
              ? "file of " + std::to_string(data_.size()) + " bytes is shorter than the magic"
              : "file does not start with the MCAP magic");
    return;
  }
  if (options_.streaming && !options_.verify_data && open_from_summary()) return;
  data_scanned_ = true;
  const unsigned threads =
      std::max(1U, std::min(options_.threads, std::max(1U, std::thread::hardware_concurrency())));
  ChunkPrefetch prefetch(data_, threads, options_.max_chunk_bytes, options_.retain_chunk_bytes,
                         options_.validate_crcs, /*data_crc=*/!mapped_);
  prefetch_ = &prefetch;
  std::uint64_t pos = kMagic.size();
  valid_end_ = pos;
  bool first = true;
  while (pos < data_.size()) {
    const std::uint64_t left = data_.size() - pos;
    if (left < kRecordPrefixSize) {
      error(ReadErrorKind::truncated, pos,
            "file ends inside a record prefix (" + std::to_string(left) +
                " of 9 bytes); last complete record ends at " + std::to_string(valid_end_));
      break;
    }
    const std::uint8_t op = data_[pos];
    std::uint64_t len = 0;
    for (int i = 0; i < 8; ++i)
      len |= static_cast<std::uint64_t>(data_[pos + 1 + static_cast<std::uint64_t>(i)]) << (8 * i);
    if (op == 0x00 || (first && op != static_cast<std::uint8_t>(Opcode::header))) {
      error(ReadErrorKind::bad_record, pos,
            first ? "first record is " + opname(op) + ", expected header" : "invalid opcode 0x00");
      first = false;
      const auto next = options_.resync ? resync_from(pos + 1) : std::nullopt;
      if (!next) break;
      pos = *next;
      continue;
    }
    if (len > left - kRecordPrefixSize) {
      // Either the file was cut here, or the length is damaged. A cut
      // file is the common case; resync finds out if more records follow.
      const auto next = options_.resync ? resync_from(pos + 1) : std::nullopt;
      if (next) {
        error(ReadErrorKind::bad_record, pos,
              opname(op) + " record declares " + std::to_string(len) +
                  " bytes, beyond the end of the file; resynchronised at offset " +
                  std::to_string(*next));
        pos = *next;
        continue;
      }
      error(ReadErrorKind::truncated, pos,
            opname(op) + " record declares " + std::to_string(len) + " bytes but only " +
                std::to_string(left - kRecordPrefixSize) +
                " remain; last complete record ends at " + std::to_string(valid_end_));
      break;
    }
    first = false;
    const View content = data_.subspan(static_cast<std::size_t>(pos + kRecordPrefixSize),
                                       static_cast<std::size_t>(len));
    const bool go_on = scan_record(pos, op, content);
    pos += kRecordPrefixSize + len;
    valid_end_ = pos;
    if (!go_on) break;
    if (mapped_ && pos >= released_ + kReleaseStep + kReleaseLag) {
      crc_to(pos - kReleaseLag);  // the data CRC needs the bytes first
      release_before(pos - kReleaseLag);
    }
  }
  finish_chunk_indexes();
  prefetch_ = nullptr;
  if (data_end_found_) {
    read_summary();
  } else if (!footer_without_data_end_ && error_count(ReadErrorKind::truncated) == 0) {
    error(ReadErrorKind::truncated, data_.size(),
          "file ends without a data end record, summary and footer");
  }
  if (summary_) check_summary();
}

bool Reader::scan_record(std::uint64_t pos, std::uint8_t op, View content) {
  if (op != static_cast<std::uint8_t>(Opcode::message_index)) finish_chunk_indexes();
  auto bad = [&](const char* what) {
    error(ReadErrorKind::bad_record, pos, opname(op) + " record malformed: " + what);
  };
  switch (static_cast<Opcode>(op)) {
    case Opcode::header:
      if (pos != kMagic.size()) {
        bad("a second header");
      } else if (!records::decode(content, header_)) {
        bad("profile/library strings do not fit");
      }
      return true;
    case Opcode::schema: {
      Schema s;
      if (!records::decode(content, s)) return bad("fields do not fit its length"), true;
      add_schema(pos, std::move(s));
      return true;
    }
    case Opcode::channel: {
      Channel c;
      if (!records::decode(content, c)) return bad("fields do not fit its length"), true;
      add_channel(pos, std::move(c));
      return true;
    }
    case Opcode::message: {
      records::MessageView m;
      if (!records::decode(content, m)) return bad("shorter than its 22-byte header"), true;
      add_message_ref(pos, m.channel_id, m.log_time, kNoChunk, pos);
      return true;
    }
    case Opcode::chunk: scan_chunk(pos, kRecordPrefixSize + content.size(), content); return true;
    case Opcode::message_index:
      scan_message_index(pos, kRecordPrefixSize + content.size(), content);
      return true;
    case Opcode::attachment: {
      AttachmentInfo a{pos, kRecordPrefixSize + content.size(), {}};
      std::uint32_t stored = 0;
      std::uint32_t computed = 0;
      if (!records::decode(content, a.attachment, stored, computed))
        return bad("fields do not fit its length"), true;
      if (options_.validate_crcs && stored != 0 && stored != computed) {
        error(ReadErrorKind::bad_crc, pos,
              "attachment \"" + a.attachment.name + "\" CRC " + hex32(stored) + ", data gives " +
                  hex32(computed));
        return true;
      }
      attachments_.push_back(std::move(a));
      ++scanned_.attachment_count;
      return true;
    }
    case Opcode::metadata: {
      MetadataInfo m{pos, kRecordPrefixSize + content.size(), {}};
      if (!records::decode(content, m.metadata)) return bad("fields do not fit its length"), true;
      metadata_.push_back(std::move(m));
      ++scanned_.metadata_count;
      return true;
    }
    case Opcode::data_end: {
      std::uint32_t crc = 0;
      if (!records::decode_data_end(content, crc)) return bad("shorter than its 4-byte CRC"), true;
      if (options_.validate_crcs && crc != 0) {
        const auto prefetched = prefetch_ ? prefetch_->data_crc(pos) : std::nullopt;
        const std::uint32_t computed = mapped_ ? crc_to(pos)
                                       : prefetched
                                           ? *prefetched
                                           : crc32(0, data_.data(), static_cast<std::size_t>(pos));
        if (computed != crc)
          error(ReadErrorKind::bad_crc, pos,
                "data section CRC " + hex32(crc) + ", bytes 0.." + std::to_string(pos) + " give " +
                    hex32(computed));
      }
      data_end_found_ = true;
      data_end_next_ = pos + kRecordPrefixSize + content.size();
      return false;  // the summary follows; read_summary() takes it from the footer
    }
    case Opcode::footer:
      // A file without DataEnd (another writer): the footer and magic end it.
      if (pos + kRecordPrefixSize + content.size() + kMagic.size() == data_.size() &&
          is_magic(data_, data_.size() - kMagic.size())) {
        error(ReadErrorKind::bad_record, pos, "footer without a preceding data end record");
        footer_without_data_end_ = true;
        return false;
      }
      bad("footer before the end of the file");
      return true;
    case Opcode::chunk_index:
    case Opcode::attachment_index:
    case Opcode::statistics:
    case Opcode::metadata_index:
    case Opcode::summary_offset:
      bad("summary record in the data section (data end missing)");
      return true;
  }
  // Reserved or application opcodes: skipped, as the spec asks.
  return true;
}

void Reader::add_schema(std::uint64_t pos, Schema s) {
  if (s.id == 0) return;  // invalid by spec; readers ignore it
  const auto it = schemas_.find(s.id);
  if (it == schemas_.end()) {
    scanned_.schema_count = static_cast<std::uint16_t>(scanned_.schema_count + 1);
    schemas_.emplace(s.id, std::move(s));
  } else if (!(it->second == s)) {
    error(ReadErrorKind::conflict, pos,
          "schema " + std::to_string(s.id) + " redefined with different content");
  }
}

void Reader::add_channel(std::uint64_t pos, Channel c) {
  if (c.schema_id != 0 && schemas_.count(c.schema_id) == 0) {
    error(ReadErrorKind::unknown_channel, pos,
          "channel " + std::to_string(c.id) + " (" + c.topic + ") refers to undefined schema " +
              std::to_string(c.schema_id));
    return;
  }
  const auto it = channels_.find(c.id);
  if (it == channels_.end()) {
    ++scanned_.channel_count;
    channels_.emplace(c.id, std::move(c));
  } else if (!(it->second == c)) {
    error(ReadErrorKind::conflict, pos,
          "channel " + std::to_string(c.id) + " redefined with different content");
  }
}

bool Reader::add_message_ref(std::uint64_t pos, std::uint16_t channel_id, std::uint64_t log_time,
                             std::uint32_t chunk, std::uint64_t offset) {
  if (channels_.count(channel_id) == 0) {
    error(ReadErrorKind::unknown_channel, pos,
          "message on undefined channel " + std::to_string(channel_id) +
              (chunk == kNoChunk ? std::string()
                                 : " at offset " + std::to_string(offset) + " in the chunk"));
    return false;
  }
  if (options_.streaming && chunk != kNoChunk) {
    chunk_scratch_.push_back({log_time, offset, chunk, channel_id, 0});
  } else {
    messages_.push_back({log_time, offset, chunk, channel_id, 0});
  }
  if (scanned_.message_count == 0)
    scanned_.message_start_time = scanned_.message_end_time = log_time;
  scanned_.message_start_time = std::min(scanned_.message_start_time, log_time);
  scanned_.message_end_time = std::max(scanned_.message_end_time, log_time);
  ++scanned_.message_count;
  ++scanned_.channel_message_counts[channel_id];
  return true;
}

bool Reader::load_chunk(std::size_t i, std::vector<std::uint8_t>& out, std::string& err) const {
  return decompress_chunk(i, out, err, options_.validate_crcs);
}

std::shared_ptr<const std::vector<std::uint8_t>> Reader::retained_chunk(std::size_t i) const {
  return i < retained_.size() ? retained_[i] : nullptr;
}

bool Reader::decompress_chunk(std::size_t i, std::vector<std::uint8_t>& out, std::string& err,
                              bool check_crc) const {
  return decompress_chunk(i, chunk_read_, out, err, check_crc);
}

bool Reader::decompress_chunk(std::size_t i, std::vector<std::uint8_t>& stored_scratch,
                              std::vector<std::uint8_t>& out, std::string& err,
                              bool check_crc) const {
  if (i >= chunks_.size()) {
    err = "no such chunk";
    return false;
  }
  const ChunkInfo& c = chunks_[i];
  View content;
  if (fd_ >= 0) {
    stored_scratch.resize(static_cast<std::size_t>(c.length - kRecordPrefixSize));
    if (!read_at(fd_, stored_scratch.data(), stored_scratch.size(), c.offset + kRecordPrefixSize)) {
      err = "cannot read the chunk: " + errno_text(errno);
      return false;
    }
    content = stored_scratch;
  } else {
    content = data_.subspan(static_cast<std::size_t>(c.offset + kRecordPrefixSize),
                            static_cast<std::size_t>(c.length - kRecordPrefixSize));
  }
  ChunkHeader h;
  View stored;
  if (!records::decode(content, h, stored)) {
    err = "chunk header does not fit its length";
    return false;
  }
  const bool inflated =
      decompress(h.compression, stored, h.uncompressed_size, options_.max_chunk_bytes, out, err);
  // Read once per pass: not worth keeping resident (nor its message
  // indexes). Read with pread from a reader opened from the summary it
  // never was (nothing touched the mapping's pages there), and a madvise
  // per chunk would be a syscall for nothing; after a scan, which read the
  // chunks through the mapping, its pages go.
  if (fd_ < 0 || data_scanned_) release_range(c.offset, c.length + c.message_index_length);
  if (!inflated) return false;
  if (check_crc && h.uncompressed_crc != 0) {
    const std::uint32_t crc = crc32(0, out.data(), out.size());
    if (crc != h.uncompressed_crc) {
      err = "chunk CRC " + hex32(h.uncompressed_crc) + ", decompressed records give " + hex32(crc);
      return false;
    }
  }
  return true;
}

void Reader::scan_chunk(std::uint64_t pos, std::uint64_t length, View content) {
  ChunkInfo info;
  info.offset = pos;
  info.length = length;
  View stored;
  if (!records::decode(content, info.header, stored)) {
    error(ReadErrorKind::bad_record, pos,
          "chunk record malformed: its records field does not fit its length");
    return;
  }
  const auto index = chunks_.size();
  chunks_.push_back(info);
  chunk_messages_.push_back({messages_.size(), messages_.size()});
  last_chunk_ = index;
  ChunkInfo& c = chunks_.back();
  chunk_scratch_.clear();
  // Decompressed on another thread when prefetched (same result).
  ChunkPrefetch::Chunk* pre = prefetch_ ? prefetch_->take(pos) : nullptr;
  std::vector<std::uint8_t>& records_buf = pre ? pre->records : scan_buffer_;
  std::string err;
  const bool decompressed =
      pre ? pre->ok
          : decompress(c.header.compression, stored, c.header.uncompressed_size,
                       options_.max_chunk_bytes, records_buf, err);
  if (!decompressed) {
    error(ReadErrorKind::bad_chunk, pos, "chunk: " + (pre ? pre->error : err));
    return;
  }
  if (options_.validate_crcs && c.header.uncompressed_crc != 0) {
    const std::uint32_t crc = pre ? pre->crc : crc32(0, records_buf.data(), records_buf.size());
    if (crc != c.header.uncompressed_crc) {
      error(ReadErrorKind::bad_crc, pos,
            "chunk CRC " + hex32(c.header.uncompressed_crc) + ", decompressed records give " +
                hex32(crc));
      return;
    }
  }
  // Parse the records inside; a chunk is valid only if all of it parses.
  const View recs(records_buf);
  std::uint64_t p = 0;
  bool ok = true;
  std::uint64_t min_t = UINT64_MAX;
  std::uint64_t max_t = 0;
  const std::size_t first_message = messages_.size();
  const Statistics before = scanned_;  // restored if the chunk is not valid (streaming)
  while (p < recs.size()) {
    const std::uint64_t left = recs.size() - p;
    if (left < kRecordPrefixSize) {
      error(ReadErrorKind::bad_chunk, pos,
            "chunk records end inside a record prefix at records offset " + std::to_string(p));
      ok = false;
      break;
    }
    const std::uint8_t op = recs[p];
    std::uint64_t len = 0;
    for (int i = 0; i < 8; ++i)
      len |= static_cast<std::uint64_t>(recs[p + 1 + static_cast<std::uint64_t>(i)]) << (8 * i);
    if (len > left - kRecordPrefixSize) {
      error(ReadErrorKind::bad_chunk, pos,
            opname(op) + " record at records offset " + std::to_string(p) + " declares " +
                std::to_string(len) + " bytes, beyond the chunk's records");
      ok = false;
      break;
    }
    const View inner = recs.subspan(static_cast<std::size_t>(p + kRecordPrefixSize),
                                    static_cast<std::size_t>(len));
    if (op == static_cast<std::uint8_t>(Opcode::message)) {
      records::MessageView m;
      if (!records::decode(inner, m)) {
        error(ReadErrorKind::bad_chunk, pos,
              "message at records offset " + std::to_string(p) + " shorter than its header");
        ok = false;
        break;
      }
      if (add_message_ref(pos, m.channel_id, m.log_time, static_cast<std::uint32_t>(index), p)) {
        min_t = std::min(min_t, m.log_time);
        max_t = std::max(max_t, m.log_time);
      }
    } else if (op == static_cast<std::uint8_t>(Opcode::schema)) {
      Schema s;
      if (!records::decode(inner, s)) {
        error(ReadErrorKind::bad_chunk, pos,
              "schema at records offset " + std::to_string(p) + " malformed");
        ok = false;
        break;
      }
      add_schema(pos, std::move(s));
    } else if (op == static_cast<std::uint8_t>(Opcode::channel)) {
      Channel ch;
      if (!records::decode(inner, ch)) {
        error(ReadErrorKind::bad_chunk, pos,
              "channel at records offset " + std::to_string(p) + " malformed");
        ok = false;
        break;
      }
      add_channel(pos, std::move(ch));
    } else if (op < 0x80) {
      error(ReadErrorKind::bad_chunk, pos,
            opname(op) + " record inside a chunk at records offset " + std::to_string(p));
      ok = false;
      break;
    }
    p += kRecordPrefixSize + len;
  }
  if (!ok && options_.streaming) {
    // Forget this chunk's messages: a chunk is read whole or not at all.
    chunk_scratch_.clear();
    scanned_ = before;
    return;
  }
  if (!ok) {
    // Forget this chunk's messages: a chunk is read whole or not at all.
    for (std::size_t i = first_message; i < messages_.size(); ++i) {
      const auto& m = messages_[i];
      --scanned_.message_count;
      if (--scanned_.channel_message_counts[m.channel_id] == 0)
        scanned_.channel_message_counts.erase(m.channel_id);
    }
    messages_.resize(first_message);
    // Start/end times are recomputed lazily from valid chunks.
    scanned_.message_start_time = scanned_.message_end_time = 0;
    bool any = false;
    for (const auto& m : messages_) {
      if (!any) scanned_.message_start_time = scanned_.message_end_time = m.log_time;
      any = true;
      scanned_.message_start_time = std::min(scanned_.message_start_time, m.log_time);
      scanned_.message_end_time = std::max(scanned_.message_end_time, m.log_time);
    }
    return;
  }
  c.message_count = options_.streaming ? chunk_scratch_.size() : messages_.size() - first_message;
  chunk_messages_.back().second = messages_.size();
  if (c.message_count > 0 &&
      (c.header.message_start_time != min_t || c.header.message_end_time != max_t)) {
    error(ReadErrorKind::bad_index, pos,
          "chunk declares log times " + std::to_string(c.header.message_start_time) + ".." +
              std::to_string(c.header.message_end_time) + ", its messages span " +
              std::to_string(min_t) + ".." + std::to_string(max_t));
  }
  c.valid = true;
  ++scanned_.chunk_count;
  if (retained_bytes_ + records_buf.size() <= options_.retain_chunk_bytes) {
    retained_bytes_ += records_buf.size();
    retained_.resize(chunks_.size());
    retained_[index] = std::make_shared<const std::vector<std::uint8_t>>(std::move(records_buf));
    records_buf = {};
  }
}

void Reader::scan_message_index(std::uint64_t pos, std::uint64_t length, View content) {
  MessageIndex mi;
  if (!records::decode(content, mi)) {
    error(ReadErrorKind::bad_record, pos,
          "message index record malformed: entries do not fit its length");
    return;
  }
  if (!last_chunk_) {
    error(ReadErrorKind::bad_index, pos, "message index record not preceded by a chunk");
    return;
  }
  ChunkInfo& c = chunks_[*last_chunk_];
  if (c.message_index_offsets.count(mi.channel_id) != 0) {
    error(ReadErrorKind::bad_index, pos,
          "second message index for channel " + std::to_string(mi.channel_id) + " after one chunk");
    return;
  }
  c.message_index_offsets[mi.channel_id] = pos;
  c.message_index_length += length;
  if (!c.valid) return;  // nothing to check against
  // Every entry must point at a message of this channel with this log time,
  // and every message of the channel must have an entry.
  std::vector<std::pair<std::uint64_t, std::uint64_t>> actual;  // (offset, log_time)
  if (options_.streaming) {
    for (const Located& m : chunk_scratch_)
      if (m.channel_id == mi.channel_id) actual.push_back({m.offset, m.log_time});
  } else {
    const auto [b, e] = chunk_messages_[*last_chunk_];
    for (std::size_t i = b; i < e; ++i)
      if (messages_[i].channel_id == mi.channel_id)
        actual.push_back({messages_[i].offset, messages_[i].log_time});
  }
  std::vector<std::pair<std::uint64_t, std::uint64_t>> listed;
  listed.reserve(mi.records.size());
  for (const auto& r : mi.records) listed.push_back({r.offset, r.log_time});
  std::sort(listed.begin(), listed.end());
  if (listed != actual) {
    error(
        ReadErrorKind::bad_index, pos,
        "message index for channel " + std::to_string(mi.channel_id) + " lists " +
            std::to_string(listed.size()) + " entries; the chunk at offset " +
            std::to_string(c.offset) + " has " + std::to_string(actual.size()) +
            (listed.size() == actual.size() ? " messages at other offsets or times" : " messages"));
  }
}

void Reader::finish_chunk_indexes() {
  if (!last_chunk_) return;
  ChunkInfo& c = chunks_[*last_chunk_];
  const std::size_t idx = *last_chunk_;
  last_chunk_.reset();
  c.channel_mask = channel_mask_of(c.message_index_offsets);
  if (options_.streaming) {
    // Only a digest of the offsets is kept (a map per chunk is most of a
    // long recording's reader).
    c.message_index_digest = message_index_digest(c.message_index_offsets);
    const auto offsets = std::move(c.message_index_offsets);
    c.message_index_offsets = {};
    if (!c.valid || offsets.empty()) return;
    for (const Located& m : chunk_scratch_) {
      if (offsets.count(m.channel_id) == 0) {
        c.channel_mask = ChunkInfo::kAnyChannel;  // the index cannot say what it holds
        error(ReadErrorKind::bad_index, c.offset,
              "chunk has messages on channel " + std::to_string(m.channel_id) +
                  " but no message index for it");
        return;
      }
    }
    return;
  }
  if (!c.valid || c.message_index_offsets.empty()) return;  // unindexed chunks are allowed
  const auto [b, e] = chunk_messages_[idx];
  for (std::size_t i = b; i < e; ++i) {
    if (c.message_index_offsets.count(messages_[i].channel_id) == 0) {
      c.channel_mask = ChunkInfo::kAnyChannel;  // the index cannot say what it holds
      error(ReadErrorKind::bad_index, c.offset,
            "chunk has messages on channel " + std::to_string(messages_[i].channel_id) +
                " but no message index for it");
      return;
    }
  }
}

std::optional<std::uint64_t> Reader::resync_from(std::uint64_t pos) const {
  for (std::uint64_t p = pos; p + kRecordPrefixSize <= data_.size(); ++p) {
    const std::uint8_t op = data_[p];
    if (op != 0x03 && op != 0x04 && op != 0x06 && op != 0x09 && op != 0x0C) continue;
    std::uint64_t len = 0;
    for (int i = 0; i < 8; ++i)
      len |= static_cast<std::uint64_t>(data_[p + 1 + static_cast<std::uint64_t>(i)]) << (8 * i);
    if (len > data_.size() - p - kRecordPrefixSize) continue;
    const View content = data_.subspan(static_cast<std::size_t>(p + kRecordPrefixSize),
                                       static_cast<std::size_t>(len));
    if (exact_record(op, content, options_.validate_crcs)) return p;
  }
  return std::nullopt;
}

// ---------------------------------------------------------------- summary

void Reader::read_summary() {
  const std::uint64_t size = data_.size();
  if (size < data_end_next_ + kFooterTailSize) {
    error(ReadErrorKind::truncated, data_end_next_,
          "file ends " + std::to_string(size - data_end_next_) +
              " bytes after the data end record, before a complete footer");
    return;
  }
  if (!is_magic(data_, size - kMagic.size())) {
    error(ReadErrorKind::bad_magic, size - kMagic.size(),
          "file does not end with the MCAP magic (truncated or damaged tail)");
    return;
  }
  const std::uint64_t footer_at = size - kFooterTailSize;
  if (data_[footer_at] != static_cast<std::uint8_t>(Opcode::footer)) {
    error(ReadErrorKind::bad_record, footer_at, "no footer record before the trailing magic");
    return;
  }
  bytes::In prefix(data_.subspan(static_cast<std::size_t>(footer_at + 1), 8));
  std::uint64_t flen = 0;
  prefix.u64(flen);
  if (flen != kFooterContentSize) {
    error(ReadErrorKind::bad_record, footer_at,
          "footer length " + std::to_string(flen) + ", expected 20");
    return;
  }
  Footer f;
  records::decode(
      data_.subspan(static_cast<std::size_t>(footer_at + kRecordPrefixSize), kFooterContentSize),
      f);
  Summary s;
  if (f.summary_start == 0) {
    if (f.summary_offset_start != 0)
      error(ReadErrorKind::bad_record, footer_at, "footer has summary offsets but no summary");
    if (data_end_next_ != footer_at)
      error(ReadErrorKind::bad_record, data_end_next_,
            "bytes between data end and footer but the footer names no summary");
    summary_ = s;
    return;
  }
  if (f.summary_start != data_end_next_) {
    error(ReadErrorKind::bad_index, footer_at,
          "footer summary_start " + std::to_string(f.summary_start) +
              ", but the summary begins at " + std::to_string(data_end_next_));
    return;
  }
  const std::uint64_t summary_end =
      f.summary_offset_start != 0 ? f.summary_offset_start : footer_at;
  if (summary_end < f.summary_start || summary_end > footer_at) {
    error(ReadErrorKind::bad_index, footer_at,
          "footer summary_offset_start " + std::to_string(f.summary_offset_start) +
              " outside the summary");
    return;
  }
  if (options_.validate_crcs && f.summary_crc != 0) {
    const std::uint64_t crc_end = footer_at + kRecordPrefixSize + 16;
    const std::uint32_t crc = crc32(0, data_.data() + f.summary_start,
                                    static_cast<std::size_t>(crc_end - f.summary_start));
    if (crc != f.summary_crc) {
      error(ReadErrorKind::bad_crc, f.summary_start,
            "summary CRC " + hex32(f.summary_crc) + ", summary bytes give " + hex32(crc));
      return;
    }
  }
  s.summary_start = f.summary_start;
  if (options_.streaming) {
    // The CRC paged the summary in (an hour's is 25 MB of chunk indexes):
    // released now and behind the parse below, so it never is resident
    // whole. And one ChunkInfo per chunk index, counted first, allocated
    // once: a growing vector would hold up to three times that while it
    // reallocates.
    release_range(f.summary_start, summary_end - f.summary_start);
    std::size_t chunk_indexes = 0;
    for (std::uint64_t p = f.summary_start; summary_end - p >= kRecordPrefixSize;) {
      const std::uint64_t len = bytes::le64(data_, p + 1);
      if (len > summary_end - p - kRecordPrefixSize) break;  // the parse reports it
      if (data_[p] == static_cast<std::uint8_t>(Opcode::chunk_index)) ++chunk_indexes;
      p += kRecordPrefixSize + len;
    }
    summary_chunks_.reserve(chunk_indexes);
  }
  // Records of the summary, then of the summary offset section.
  std::uint64_t pos = f.summary_start;
  std::uint64_t released_to = f.summary_start;
  std::uint8_t last_op = 0;
  std::vector<std::uint8_t> seen_groups;
  auto parse_section = [&](std::uint64_t end, bool offsets) -> bool {
    while (pos < end) {
      if (end - pos < kRecordPrefixSize) {
        error(ReadErrorKind::bad_record, pos, "summary ends inside a record prefix");
        return false;
      }
      const std::uint8_t op = data_[pos];
      std::uint64_t len = 0;
      for (int i = 0; i < 8; ++i)
        len |= static_cast<std::uint64_t>(data_[pos + 1 + static_cast<std::uint64_t>(i)])
               << (8 * i);
      if (len > end - pos - kRecordPrefixSize) {
        error(ReadErrorKind::bad_record, pos,
              opname(op) + " summary record declares " + std::to_string(len) +
                  " bytes, beyond its section");
        return false;
      }
      const View content = data_.subspan(static_cast<std::size_t>(pos + kRecordPrefixSize),
                                         static_cast<std::size_t>(len));
      bool ok = true;
      if (!offsets && op != last_op) {
        if (std::find(seen_groups.begin(), seen_groups.end(), op) != seen_groups.end())
          error(ReadErrorKind::bad_record, pos,
                "summary records not grouped by opcode (" + opname(op) + " again)");
        seen_groups.push_back(op);
        last_op = op;
      }
      switch (static_cast<Opcode>(op)) {
        case Opcode::schema: {
          Schema x;
          ok = !offsets && records::decode(content, x);
          if (ok) s.schemas.push_back(std::move(x));
          break;
        }
        case Opcode::channel: {
          Channel x;
          ok = !offsets && records::decode(content, x);
          if (ok) s.channels.push_back(std::move(x));
          break;
        }
        case Opcode::chunk_index: {
          ChunkIndex x;
          ok = !offsets && records::decode(content, x);
          if (ok) ++s.chunk_index_count;
          if (ok && options_.streaming) {
            summary_chunks_.push_back(chunk_info_of(x));
          } else if (ok) {
            s.chunk_indexes.push_back(std::move(x));
          }
          break;
        }
        case Opcode::attachment_index: {
          AttachmentIndex x;
          ok = !offsets && records::decode(content, x);
          if (ok) s.attachment_indexes.push_back(std::move(x));
          break;
        }
        case Opcode::metadata_index: {
          MetadataIndex x;
          ok = !offsets && records::decode(content, x);
          if (ok) s.metadata_indexes.push_back(std::move(x));
          break;
        }
        case Opcode::statistics: {
          Statistics x;
          ok = !offsets && !s.statistics && records::decode(content, x);
          if (ok) s.statistics = std::move(x);
          break;
        }
        case Opcode::summary_offset: {
          SummaryOffset x;
          ok = offsets && records::decode(content, x);
          if (ok) s.summary_offsets.push_back(x);
          break;
        }
        default: ok = op >= 0x80;  // application records may appear; MCAP ones here may not
      }
      if (!ok)
        error(ReadErrorKind::bad_record, pos,
              opname(op) + " record malformed or not allowed in the " +
                  (offsets ? "summary offset section" : "summary"));
      pos += kRecordPrefixSize + len;
      if (options_.streaming && pos - released_to >= kSummaryReleaseStep) {
        release_range(released_to, pos - released_to);
        released_to = pos;
      }
    }
    return true;
  };
  if (!parse_section(summary_end, false)) return;
  if (f.summary_offset_start != 0 && !parse_section(footer_at, true)) return;
  summary_ = std::move(s);
}

void Reader::check_summary() {
  const Summary& s = *summary_;
  const std::uint64_t at = s.summary_start;
  for (const auto& x : s.schemas) {
    const auto it = schemas_.find(x.id);
    if (it == schemas_.end() || !(it->second == x))
      error(ReadErrorKind::bad_index, at,
            "summary schema " + std::to_string(x.id) + " does not match the data section");
  }
  for (const auto& x : s.channels) {
    const auto it = channels_.find(x.id);
    if (it == channels_.end() || !(it->second == x))
      error(ReadErrorKind::bad_index, at,
            "summary channel " + std::to_string(x.id) + " does not match the data section");
  }
  // Chunk indexes against the chunks scanned (same offsets, same facts).
  std::map<std::uint64_t, const ChunkInfo*> by_offset;
  for (const auto& c : chunks_) by_offset[c.offset] = &c;
  for (const auto& ci : summary_chunks_) {  // streaming: the compact copies
    const auto it = by_offset.find(ci.offset);
    if (it == by_offset.end()) {
      error(ReadErrorKind::bad_index, at,
            "chunk index points at offset " + std::to_string(ci.offset) +
                ", where no chunk was read");
      continue;
    }
    const ChunkInfo& c = *it->second;
    if (ci.length != c.length || ci.header.compression != c.header.compression ||
        ci.header.compressed_size != c.header.compressed_size ||
        ci.header.uncompressed_size != c.header.uncompressed_size ||
        ci.header.message_start_time != c.header.message_start_time ||
        ci.header.message_end_time != c.header.message_end_time ||
        ci.message_index_digest != c.message_index_digest ||
        ci.message_index_length != c.message_index_length)
      error(ReadErrorKind::bad_index, at,
            "chunk index for the chunk at offset " + std::to_string(c.offset) +
                " disagrees with the chunk or its message indexes");
  }
  for (const auto& ci : s.chunk_indexes) {
    const auto it = by_offset.find(ci.chunk_start_offset);
    if (it == by_offset.end()) {
      error(ReadErrorKind::bad_index, at,
            "chunk index points at offset " + std::to_string(ci.chunk_start_offset) +
                ", where no chunk was read");
      continue;
    }
    const ChunkInfo& c = *it->second;
    if (ci.chunk_length != c.length || ci.compression != c.header.compression ||
        ci.compressed_size != c.header.compressed_size ||
        ci.uncompressed_size != c.header.uncompressed_size ||
        ci.message_start_time != c.header.message_start_time ||
        ci.message_end_time != c.header.message_end_time ||
        ci.message_index_offsets != c.message_index_offsets ||
        ci.message_index_length != c.message_index_length)
      error(ReadErrorKind::bad_index, at,
            "chunk index for the chunk at offset " + std::to_string(c.offset) +
                " disagrees with the chunk or its message indexes");
  }
  if (s.chunk_index_count == 0 && !chunks_.empty()) {
    // Both optional (spec: "Summary Section", "Chunk Index"): the scan
    // found every chunk anyway, so this is no damage.
    const std::string found =
        std::to_string(chunks_.size()) + " chunks found by scanning the data section instead";
    if (s.summary_start == 0)
      warning(ReadWarningKind::no_summary, data_.size() - kFooterTailSize,
              "the footer names no summary section; " + found);
    else
      warning(ReadWarningKind::no_chunk_indexes, at,
              "the summary has no chunk index records; " + found);
  } else if (s.chunk_index_count != chunks_.size()) {
    error(ReadErrorKind::bad_index, at,
          "summary has " + std::to_string(s.chunk_index_count) + " chunk indexes, file has " +
              std::to_string(chunks_.size()) + " chunks (a summary indexes all chunks or none)");
  }
  for (const auto& ai : s.attachment_indexes) {
    const auto it = std::find_if(attachments_.begin(), attachments_.end(),
                                 [&](const AttachmentInfo& a) { return a.offset == ai.offset; });
    if (it == attachments_.end() || it->length != ai.length || it->attachment.name != ai.name ||
        it->attachment.media_type != ai.media_type || it->attachment.data.size() != ai.data_size ||
        it->attachment.log_time != ai.log_time || it->attachment.create_time != ai.create_time)
      error(ReadErrorKind::bad_index, at,
            "attachment index \"" + ai.name + "\" at offset " + std::to_string(ai.offset) +
                " disagrees with the file");
  }
  for (const auto& mi : s.metadata_indexes) {
    const auto it = std::find_if(metadata_.begin(), metadata_.end(),
                                 [&](const MetadataInfo& m) { return m.offset == mi.offset; });
    if (it == metadata_.end() || it->length != mi.length || it->metadata.name != mi.name)
      error(ReadErrorKind::bad_index, at,
            "metadata index \"" + mi.name + "\" at offset " + std::to_string(mi.offset) +
                " disagrees with the file");
  }
  for (const auto& so : s.summary_offsets) {
    bool ok = so.group_start >= s.summary_start && so.group_length >= kRecordPrefixSize &&
              so.group_start <= data_.size() && so.group_length <= data_.size() - so.group_start &&
              data_[so.group_start] == so.group_opcode;
    if (!ok)
      error(ReadErrorKind::bad_index, so.group_start,
            "summary offset for " + opname(so.group_opcode) + " points outside its group");
  }
  if (s.statistics) {
    const Statistics& st = *s.statistics;
    auto check = [&](const char* what, std::uint64_t stored, std::uint64_t found) {
      if (stored != found)
        error(ReadErrorKind::bad_index, at,
              std::string("statistics ") + what + " " + std::to_string(stored) + ", file has " +
                  std::to_string(found));
    };
    check("message_count", st.message_count, scanned_.message_count);
    check("schema_count", st.schema_count, scanned_.schema_count);
    check("channel_count", st.channel_count, scanned_.channel_count);
    check("attachment_count", st.attachment_count, scanned_.attachment_count);
    check("metadata_count", st.metadata_count, scanned_.metadata_count);
    check("chunk_count", st.chunk_count, chunks_.size());
    check("message_start_time", st.message_start_time, scanned_.message_start_time);
    check("message_end_time", st.message_end_time, scanned_.message_end_time);
    if (!st.channel_message_counts.empty() &&
        st.channel_message_counts != scanned_.channel_message_counts)
      error(ReadErrorKind::bad_index, at,
            "statistics per-channel message counts disagree with the file");
  }
}

// ---------------------------------------------------------------- iteration

std::uint64_t Reader::for_each_message(Order order,
                                       const std::function<bool(const MessageRef&)>& fn) const {
  if (options_.streaming) {
    MessageStream stream(*this, order);
    std::uint64_t delivered = 0;
    while (const MessageRef* m = stream.next()) {
      ++delivered;
      if (!fn(*m)) break;
    }
    return delivered;
  }
  // Recorders write nearly in time order; a log-time pass that needs
  // sorting sorts positions into messages_ (4 bytes each), not a copy.
  const auto earlier = [](const Located& a, const Located& b) { return a.log_time < b.log_time; };
  std::vector<std::uint32_t> sorted;
  if (order == Order::log_time && !std::is_sorted(messages_.begin(), messages_.end(), earlier)) {
    sorted.resize(messages_.size());
    for (std::size_t i = 0; i < sorted.size(); ++i) sorted[i] = static_cast<std::uint32_t>(i);
    std::stable_sort(sorted.begin(), sorted.end(), [&](std::uint32_t a, std::uint32_t b) {
      return messages_[a].log_time < messages_[b].log_time;
    });
  }
  const auto at = [&](std::size_t i) -> const Located& {
    return sorted.empty() ? messages_[i] : messages_[sorted[i]];
  };
  const std::size_t count = messages_.size();
  // Each chunk is decompressed when its first message is due and dropped
  // after its last one; non-overlapping chunks keep one in memory.
  std::vector<std::size_t> last_use(chunks_.size(), 0);
  for (std::size_t i = 0; i < count; ++i)
    if (at(i).chunk != kNoChunk) last_use[at(i).chunk] = i;
  std::map<std::uint32_t, std::vector<std::uint8_t>> loaded;
  std::vector<std::vector<std::uint8_t>> spare;  // dropped chunks' buffers, reused
  std::uint64_t delivered = 0;
  for (std::size_t i = 0; i < count; ++i) {
    const Located& m = at(i);
    View record;
    if (m.chunk == kNoChunk) {
      record = data_.subspan(static_cast<std::size_t>(m.offset));
    } else if (m.chunk < retained_.size() && retained_[m.chunk]) {
      record = View(*retained_[m.chunk]).subspan(static_cast<std::size_t>(m.offset));
    } else {
      auto it = loaded.find(m.chunk);
      if (it == loaded.end()) {
        std::vector<std::uint8_t> buf;
        if (!spare.empty()) {
          buf = std::move(spare.back());
          spare.pop_back();
        }
        std::string err;
        // Only messages of chunks the scan read whole (decompressed and
        // CRC-checked) are listed, so no second CRC pass.
        if (!decompress_chunk(m.chunk, buf, err, false)) continue;  // cannot happen
        it = loaded.emplace(m.chunk, std::move(buf)).first;
      }
      record = View(it->second).subspan(static_cast<std::size_t>(m.offset));
    }
    std::uint64_t len = 0;
    for (int k = 0; k < 8; ++k)
      len |= static_cast<std::uint64_t>(record[1 + static_cast<std::size_t>(k)]) << (8 * k);
    records::MessageView mv;
    records::decode(record.subspan(kRecordPrefixSize, static_cast<std::size_t>(len)), mv);
    MessageRef ref;
    ref.channel_id = mv.channel_id;
    ref.sequence = mv.sequence;
    ref.log_time = mv.log_time;
    ref.publish_time = mv.publish_time;
    ref.data = mv.data;
    ref.channel = &channels_.at(mv.channel_id);
    ref.in_chunk = m.chunk != kNoChunk;
    ref.record_offset = ref.in_chunk ? chunks_[m.chunk].offset : m.offset;
    ref.chunk = ref.in_chunk ? m.chunk : 0;
    ++delivered;
    const bool go_on = fn(ref);
    if (const auto done = loaded.find(m.chunk); done != loaded.end() && last_use[m.chunk] == i) {
      spare.push_back(std::move(done->second));
      loaded.erase(done);
    }
    if (!go_on) break;
  }
  return delivered;
}

std::uint64_t Reader::for_each_message_in_chunk(
    std::size_t i, const std::function<bool(const MessageRef&)>& fn) const {
  MessageStream stream(*this, i);
  std::uint64_t delivered = 0;
  while (const MessageRef* m = stream.next()) {
    ++delivered;
    if (!fn(*m)) break;
  }
  return delivered;
}

std::uint64_t Reader::messages_outside_chunks() const {
  return static_cast<std::uint64_t>(std::count_if(
      messages_.begin(), messages_.end(), [](const Located& m) { return m.chunk == kNoChunk; }));
}

std::vector<Message> Reader::read_all(Order order) const {
  std::vector<Message> out;
  out.reserve(messages_.size());
  for_each_message(order, [&](const MessageRef& m) {
    out.push_back(
        {m.channel_id, m.sequence, m.log_time, m.publish_time, {m.data.begin(), m.data.end()}});
    return true;
  });
  return out;
}

}  // namespace demtrack::mcap
