#include "sim/mcap/mcap_writer.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <limits>
#include <system_error>

#include "sim/mcap/mcap_records.hpp"

namespace demtrack::mcap {

std::string errno_text(int e) {
  const char* name = ::strerrorname_np(e);
  return std::string(std::generic_category().message(e)) + " (" +
         (name != nullptr ? std::string(name) : "errno " + std::to_string(e)) + ")";
}

// ---------------------------------------------------------------- outputs

namespace {

// create_new: O_EXCL for a new file; an existing FIFO or device as it is.
int open_new(const std::string& path) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd >= 0) {
    // Nobody else has the file yet, so this cannot block; a failure (a
    // filesystem without locks) only loses the in-use hint.
    (void)::flock(fd, LOCK_EX | LOCK_NB);
    return fd;
  }
  if (errno != EEXIST) return -1;
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return -1;
  if (!S_ISFIFO(st.st_mode) && !S_ISCHR(st.st_mode)) {
    errno = EEXIST;
    return -1;
  }
  return ::open(path.c_str(), O_WRONLY | O_CLOEXEC);
}

}  // namespace

bool file_in_use(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;
  const bool busy = ::flock(fd, LOCK_SH | LOCK_NB) != 0 && errno == EWOULDBLOCK;
  ::close(fd);
  return busy;
}

std::unique_ptr<FileOutput> FileOutput::open(const std::string& path, std::string& error,
                                             OpenMode mode, int* sys_errno) {
  const int fd = mode == OpenMode::create_new
                     ? open_new(path)
                     : ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) {
    const int e = errno;
    error = "cannot open " + path + " for writing: " + errno_text(e);
    if (e == EEXIST) error += "; an existing file is never overwritten";
    if (sys_errno != nullptr) *sys_errno = e;
    return nullptr;
  }
  return std::unique_ptr<FileOutput>(new FileOutput(fd));
}

FileOutput::~FileOutput() { ::close(fd_); }

int FileOutput::write(std::span<const std::uint8_t> bytes) {
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd_, bytes.data() + done, bytes.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      return errno;
    }
    if (n == 0) return EIO;
    done += static_cast<std::size_t>(n);
  }
  return 0;
}

int FileOutput::sync() { return ::fdatasync(fd_) == 0 ? 0 : errno; }

int FileOutput::truncate(std::uint64_t size) {
  if (size > static_cast<std::uint64_t>(std::numeric_limits<off_t>::max())) return EINVAL;
  if (::ftruncate(fd_, static_cast<off_t>(size)) != 0) return errno;
  // Later writes (none, the writer stops) would go to the old position.
  if (::lseek(fd_, static_cast<off_t>(size), SEEK_SET) < 0) return errno;
  return 0;
}

int MemoryOutput::write(std::span<const std::uint8_t> bytes) {
  const std::uint64_t room = capacity_ - std::min<std::uint64_t>(capacity_, bytes_.size());
  const std::size_t n = static_cast<std::size_t>(std::min<std::uint64_t>(room, bytes.size()));
  bytes_.insert(bytes_.end(), bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(n));
  return n == bytes.size() ? 0 : ENOSPC;
}

int MemoryOutput::truncate(std::uint64_t size) {
  if (size < bytes_.size()) bytes_.resize(static_cast<std::size_t>(size));
  return 0;
}

// ---------------------------------------------------------------- writer

Writer::Writer(std::unique_ptr<Output> out, WriterOptions options)
    : owned_(std::move(out)),
      out_(owned_.get()),
      options_(std::move(options)),
      compressor_(options_.compression, options_.compression_level) {
  start();
}

Writer::Writer(Output& out, WriterOptions options)
    : out_(&out),
      options_(std::move(options)),
      compressor_(options_.compression, options_.compression_level) {
  start();
}

void Writer::start() {
  if (out_ == nullptr) {
    failed_ = true;
    error_.message = "no output";
    return;
  }
  record_buf_.assign(kMagic.begin(), kMagic.end());
  records::encode(record_buf_, Header{options_.profile, options_.library});
  emit(record_buf_, true);
}

std::unique_ptr<Writer> Writer::open_file(const std::string& path, WriterOptions options) {
  std::string err;
  auto file = FileOutput::open(path, err);
  auto w = std::make_unique<Writer>(std::move(file), std::move(options));
  if (!err.empty()) w->error_.message = err;
  return w;
}

void Writer::set_open_error(std::string message, int sys_errno) {
  if (out_ != nullptr) return;
  error_.message = std::move(message);
  error_.sys_errno = sys_errno;
}

Writer::~Writer() { close(); }

bool Writer::emit(const std::vector<std::uint8_t>& bytes, bool sync_after) {
  if (failed_) return false;
  const int e = out_->write(bytes);
  if (e != 0) {
    failed_ = true;
    error_.sys_errno = e;
    error_.offset = offset_;
    error_.message = "MCAP write of " + std::to_string(bytes.size()) + " bytes at offset " +
                     std::to_string(offset_) + " failed: " + errno_text(e) + "; recording stopped";
    // Drop the partial record so the file ends on a record boundary.
    const int t = out_->truncate(offset_);
    error_.message += t == 0 ? ", file kept up to offset " + std::to_string(offset_)
                             : ", partial tail not removed (" + errno_text(t) + ")";
    return false;
  }
  data_crc_ = crc32(data_crc_, bytes.data(), bytes.size());
  offset_ += bytes.size();
  if (sync_after && options_.sync == SyncPolicy::every_chunk) {
    const int s = out_->sync();
    if (s != 0) {
      failed_ = true;
      error_.sys_errno = s;
      error_.offset = offset_;
      error_.message = "MCAP fdatasync at offset " + std::to_string(offset_) +
                       " failed: " + errno_text(s) + "; recording stopped";
      return false;
    }
  }
  return true;
}

bool Writer::reject(std::string message) {
  ++rejected_;
  error_.sys_errno = 0;
  error_.offset = offset_;
  error_.message = std::move(message);
  return false;
}

std::uint16_t Writer::add_schema(std::string_view name, std::string_view encoding,
                                 std::span<const std::uint8_t> data) {
  if (failed_ || closed_) return 0;
  if (schemas_.size() >= std::numeric_limits<std::uint16_t>::max())
    return reject("too many schemas"), 0;
  if (data.size() > std::numeric_limits<std::uint32_t>::max())
    return reject("schema data above 4 GiB"), 0;
  Schema s;
  s.id = static_cast<std::uint16_t>(schemas_.size() + 1);
  s.name = name;
  s.encoding = encoding;
  s.data.assign(data.begin(), data.end());
  record_buf_.clear();
  records::encode(record_buf_, s);
  if (!emit(record_buf_, true)) return 0;
  schemas_.push_back(std::move(s));
  stats_.schema_count = static_cast<std::uint16_t>(schemas_.size());
  return schemas_.back().id;
}

std::uint16_t Writer::add_schema(std::string_view name, std::string_view encoding,
                                 std::string_view text) {
  return add_schema(name, encoding,
                    std::span<const std::uint8_t>(
                        reinterpret_cast<const std::uint8_t*>(text.data()), text.size()));
}

std::uint16_t Writer::add_channel(std::uint16_t schema_id, std::string_view topic,
                                  std::string_view message_encoding, const StringMap& metadata,
                                  std::uint8_t chunk_group) {
  if (failed_ || closed_) return 0;
  if (chunk_group >= kMaxChunkGroups)
    return reject("add_channel: chunk group " + std::to_string(chunk_group) + " is not below " +
                  std::to_string(kMaxChunkGroups)),
           0;
  if (schema_id > schemas_.size())
    return reject("add_channel: unknown schema id " + std::to_string(schema_id)), 0;
  if (channels_.size() >= std::numeric_limits<std::uint16_t>::max())
    return reject("too many channels"), 0;
  Channel c;
  c.id = static_cast<std::uint16_t>(channels_.size() + 1);
  c.schema_id = schema_id;
  c.topic = topic;
  c.message_encoding = message_encoding;
  c.metadata = metadata;
  record_buf_.clear();
  records::encode(record_buf_, c);
  if (!emit(record_buf_, true)) return 0;
  channels_.push_back(std::move(c));
  group_of_channel_.push_back(chunk_group);
  if (open_chunks_.size() <= chunk_group) open_chunks_.resize(chunk_group + 1U);
  stats_.channel_count = static_cast<std::uint32_t>(channels_.size());
  return channels_.back().id;
}

bool Writer::write_message(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time,
                           std::uint64_t publish_time, std::span<const std::uint8_t> data,
                           std::int64_t now_ns) {
  if (failed_ || closed_) return false;
  if (channel_id == 0 || channel_id > channels_.size())
    return reject("write_message: unknown channel id " + std::to_string(channel_id));
  OpenChunk& chunk = open_chunks_[group_of_channel_[channel_id - 1U]];
  if (chunk.records.empty()) {
    chunk.opened_ns = now_ns;
    chunk.start_time = log_time;
    chunk.end_time = log_time;
  }
  chunk.index_entries[channel_id].push_back({log_time, chunk.records.size()});
  records::encode_message(chunk.records, channel_id, sequence, log_time, publish_time, data);
  chunk.start_time = std::min(chunk.start_time, log_time);
  chunk.end_time = std::max(chunk.end_time, log_time);

  if (stats_.message_count == 0) {
    stats_.message_start_time = log_time;
    stats_.message_end_time = log_time;
  }
  stats_.message_start_time = std::min(stats_.message_start_time, log_time);
  stats_.message_end_time = std::max(stats_.message_end_time, log_time);
  ++stats_.message_count;
  ++stats_.channel_message_counts[channel_id];

  if (chunk.records.size() >= options_.chunk_size && !close_chunk(chunk)) return false;
  return poll(now_ns);
}

bool Writer::close_chunk_if_old(OpenChunk& chunk, std::int64_t now_ns) {
  if (chunk.records.empty()) return true;
  // Difference in unsigned arithmetic: no overflow for any pair of times;
  // a clock that went backwards counts as "not yet".
  if (now_ns >= chunk.opened_ns &&
      static_cast<std::uint64_t>(now_ns) - static_cast<std::uint64_t>(chunk.opened_ns) >=
          static_cast<std::uint64_t>(std::max<std::int64_t>(0, options_.max_chunk_age_ns)))
    return close_chunk(chunk);
  return true;
}

bool Writer::poll(std::int64_t now_ns) {
  if (failed_ || closed_) return false;
  for (OpenChunk& chunk : open_chunks_)
    if (!close_chunk_if_old(chunk, now_ns)) return false;
  return true;
}

bool Writer::close_all_chunks() {
  for (OpenChunk& chunk : open_chunks_)
    if (!close_chunk(chunk)) return false;
  return true;
}

bool Writer::flush() {
  if (failed_ || closed_) return false;
  return close_all_chunks();
}

std::uint64_t Writer::open_chunk_bytes() const {
  std::uint64_t n = 0;
  for (const OpenChunk& chunk : open_chunks_) n += chunk.records.size();
  return n;
}

bool Writer::close_chunk(OpenChunk& chunk) {
  if (chunk.records.empty()) return true;
  ChunkHeader h;
  h.message_start_time = chunk.start_time;
  h.message_end_time = chunk.end_time;
  h.uncompressed_size = chunk.records.size();
  h.uncompressed_crc = crc32(0, chunk.records.data(), chunk.records.size());
  h.compression = std::string(to_string(options_.compression));
  std::string err;
  if (!compressor_.compress(chunk.records, compressed_, err)) {
    failed_ = true;
    error_ = {0, offset_, "MCAP chunk compression failed: " + err + "; recording stopped"};
    return false;
  }
  record_buf_.clear();
  records::encode_chunk(record_buf_, h, compressed_);
  ChunkIndex ci;
  ci.message_start_time = h.message_start_time;
  ci.message_end_time = h.message_end_time;
  ci.chunk_start_offset = offset_;
  ci.chunk_length = record_buf_.size();
  ci.compression = h.compression;
  ci.compressed_size = compressed_.size();
  ci.uncompressed_size = h.uncompressed_size;
  const std::size_t index_start = record_buf_.size();
  for (auto& [channel, entries] : chunk.index_entries) {
    // Readers binary-search the entries by time; file order breaks ties.
    std::stable_sort(entries.begin(), entries.end(),
                     [](const MessageIndexEntry& a, const MessageIndexEntry& b) {
                       return a.log_time < b.log_time;
                     });
    ci.message_index_offsets[channel] = offset_ + record_buf_.size();
    records::encode(record_buf_, MessageIndex{channel, std::move(entries)});
  }
  ci.message_index_length = record_buf_.size() - index_start;
  chunk.records.clear();
  chunk.index_entries.clear();
  if (!emit(record_buf_, true)) return false;
  // Kept as the summary will hold it: a few hundred bytes a chunk, where
  // the struct's map costs a kilobyte and more (an hour is 80,000 chunks).
  records::encode(chunk_index_records_, ci);
  ++stats_.chunk_count;
  return true;
}

std::vector<ChunkIndex> Writer::chunk_indexes() const {
  std::vector<ChunkIndex> out;
  const std::span<const std::uint8_t> all(chunk_index_records_);
  for (std::size_t p = 0; p + kRecordPrefixSize <= all.size();) {
    std::uint64_t len = 0;
    for (std::size_t i = 0; i < 8; ++i)
      len |= static_cast<std::uint64_t>(all[p + 1 + i]) << (8 * i);
    ChunkIndex ci;
    records::decode(all.subspan(p + kRecordPrefixSize, static_cast<std::size_t>(len)), ci);
    out.push_back(std::move(ci));
    p += kRecordPrefixSize + static_cast<std::size_t>(len);
  }
  return out;
}

bool Writer::write_attachment(const Attachment& a) {
  if (failed_ || closed_) return false;
  record_buf_.clear();
  records::encode(record_buf_, a);
  AttachmentIndex ai{offset_, record_buf_.size(), a.log_time, a.create_time, a.data.size(),
                     a.name,  a.media_type};
  if (!emit(record_buf_, true)) return false;
  attachment_indexes_.push_back(std::move(ai));
  stats_.attachment_count = static_cast<std::uint32_t>(attachment_indexes_.size());
  return true;
}

bool Writer::write_metadata(const Metadata& m) {
  if (failed_ || closed_) return false;
  record_buf_.clear();
  records::encode(record_buf_, m);
  MetadataIndex mi{offset_, record_buf_.size(), m.name};
  if (!emit(record_buf_, true)) return false;
  metadata_indexes_.push_back(std::move(mi));
  stats_.metadata_count = static_cast<std::uint32_t>(metadata_indexes_.size());
  return true;
}

bool Writer::close() {
  if (closed_) return !failed_;
  if (failed_) {
    closed_ = true;
    return false;
  }
  if (!close_all_chunks()) {
    closed_ = true;
    return false;
  }
  closed_ = true;
  std::vector<std::uint8_t>& b = record_buf_;
  b.clear();
  // The summary is built in one buffer; reserved at about its size, so
  // the chunk indexes (an hour's are tens of MB) are not copied again by
  // the buffer's growth, whose doubling would hold twice them at once.
  std::size_t estimate = chunk_index_records_.size() + std::size_t{64} * 1024;
  for (const auto& sc : schemas_) estimate += sc.data.size() + sc.name.size() + 64;
  for (const auto& c : channels_) estimate += c.topic.size() + 256;
  estimate += (attachment_indexes_.size() + metadata_indexes_.size()) * 256;
  b.reserve(estimate);
  records::encode_data_end(b, data_crc_);
  const std::uint64_t summary_start = offset_ + b.size();
  std::vector<SummaryOffset> groups;
  auto group = [&](Opcode op, auto&& write_all) {
    const std::uint64_t start = offset_ + b.size();
    write_all();
    const std::uint64_t end = offset_ + b.size();
    if (end > start) groups.push_back({static_cast<std::uint8_t>(op), start, end - start});
  };
  group(Opcode::schema, [&] {
    for (const auto& s : schemas_) records::encode(b, s);
  });
  group(Opcode::channel, [&] {
    for (const auto& c : channels_) records::encode(b, c);
  });
  group(Opcode::chunk_index,
        [&] { b.insert(b.end(), chunk_index_records_.begin(), chunk_index_records_.end()); });
  group(Opcode::attachment_index, [&] {
    for (const auto& a : attachment_indexes_) records::encode(b, a);
  });
  group(Opcode::metadata_index, [&] {
    for (const auto& m : metadata_indexes_) records::encode(b, m);
  });
  group(Opcode::statistics, [&] { records::encode(b, stats_); });
  const std::uint64_t summary_offset_start = offset_ + b.size();
  for (const auto& g : groups) records::encode(b, g);
  // Footer: the summary CRC covers everything from summary_start through
  // the footer's summary_offset_start field.
  const std::size_t footer_at = b.size();
  records::encode(b, Footer{summary_start, summary_offset_start, 0});
  const std::size_t crc_at = b.size() - 4;
  const std::size_t summary_at = static_cast<std::size_t>(summary_start - offset_);
  const std::uint32_t summary_crc = crc32(0, b.data() + summary_at, crc_at - summary_at);
  for (int i = 0; i < 4; ++i)
    b[crc_at + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(summary_crc >> (8 * i));
  (void)footer_at;
  b.insert(b.end(), kMagic.begin(), kMagic.end());
  return emit(b, true);
}

}  // namespace demtrack::mcap
