#include "sim/mcap/mcap_recover.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <map>

#include "sim/mcap/mcap_bytes.hpp"

namespace demtrack::mcap {

namespace {

std::optional<Compression> compression_named(const std::string& name) {
  if (name.empty()) return Compression::none;
  if (name == "zstd") return Compression::zstd;
  if (name == "lz4") return Compression::lz4;
  return std::nullopt;
}

bool read_at(int fd, std::uint8_t* out, std::size_t n, std::uint64_t offset) {
  std::size_t done = 0;
  while (done < n) {
    const ssize_t r = ::pread(fd, out + done, n - done, static_cast<off_t>(offset + done));
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) return false;
    done += static_cast<std::size_t>(r);
  }
  return true;
}

}  // namespace

FileEnds inspect_file_ends(const std::string& path) {
  FileEnds ends;
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    ends.error = errno_text(errno);
    return ends;
  }
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    ends.error = errno_text(errno);
    ::close(fd);
    return ends;
  }
  ends.readable = true;
  ends.size = static_cast<std::uint64_t>(st.st_size);
  // magic, Header opcode and length, the profile's length and up to 256 of its bytes
  std::array<std::uint8_t, kMagic.size() + kRecordPrefixSize + 4 + 256> head{};
  const std::size_t head_n =
      static_cast<std::size_t>(std::min<std::uint64_t>(ends.size, head.size()));
  if (read_at(fd, head.data(), head_n, 0) && head_n >= kMagic.size() + kRecordPrefixSize + 4 &&
      std::equal(kMagic.begin(), kMagic.end(), head.begin()) &&
      head[kMagic.size()] == static_cast<std::uint8_t>(Opcode::header)) {
    ends.mcap = true;
    bytes::In in(std::span<const std::uint8_t>(head.data(), head_n)
                     .subspan(kMagic.size() + kRecordPrefixSize));
    std::string profile;
    if (in.str(profile)) ends.profile = std::move(profile);
  }
  std::array<std::uint8_t, kFooterTailSize> tail{};
  if (ends.size >= kMagic.size() + kFooterTailSize &&
      read_at(fd, tail.data(), tail.size(), ends.size - kFooterTailSize)) {
    std::uint64_t length = 0;
    bytes::In in(std::span<const std::uint8_t>(tail).subspan(1, 8));
    (void)in.u64(length);
    ends.finished = tail[0] == static_cast<std::uint8_t>(Opcode::footer) &&
                    length == kFooterContentSize &&
                    std::equal(kMagic.begin(), kMagic.end(), tail.end() - kMagic.size());
  }
  ::close(fd);
  return ends;
}

RecoverReport recover(const Reader& in, Output& out, const RecoverOptions& options) {
  RecoverReport report;
  report.input_errors = in.errors();
  report.input_had_summary = in.has_summary();
  const bool not_mcap = !in.errors().empty() &&
                        in.errors().front().kind == ReadErrorKind::bad_magic &&
                        in.errors().front().offset == 0;
  if (in.error_count(ReadErrorKind::io) > 0 || not_mcap) {
    report.error = "input unreadable: " + in.first_error();
    return report;
  }
  WriterOptions wo;
  wo.profile = in.header().profile;
  wo.library = in.header().library.empty() ? "demtrack-mcap recover" : in.header().library;
  wo.compression = Compression::zstd;
  if (options.compression) {
    wo.compression = *options.compression;
  } else {
    for (const auto& c : in.chunks()) {
      if (const auto comp = compression_named(c.header.compression)) {
        wo.compression = *comp;
        break;
      }
    }
  }
  // The original chunk boundaries are re-imposed with flush(); no size or
  // age bound of our own.
  wo.chunk_size = UINT64_MAX;
  wo.max_chunk_age_ns = INT64_MAX;
  Writer w(out, wo);

  std::map<std::uint16_t, std::uint16_t> schema_ids;
  std::map<std::uint16_t, std::uint16_t> channel_ids;
  for (const auto& [id, s] : in.schemas()) {
    const std::uint16_t nid = w.add_schema(s.name, s.encoding, s.data);
    if (nid == 0) break;
    schema_ids[id] = nid;
    report.ids_renumbered |= nid != id;
  }
  for (const auto& [id, c] : in.channels()) {
    const std::uint16_t sid = c.schema_id == 0                ? 0
                              : schema_ids.count(c.schema_id) ? schema_ids[c.schema_id]
                                                              : 0;
    const std::uint16_t nid = w.add_channel(sid, c.topic, c.message_encoding, c.metadata);
    if (nid == 0) break;
    channel_ids[id] = nid;
    report.ids_renumbered |= nid != id;
  }

  // Everything else in file order: chunk by chunk (boundaries kept),
  // attachments and metadata where they were.
  struct Item {
    std::uint64_t offset;
    int kind;  // 0 message group (chunk or loose message), 1 attachment, 2 metadata
    std::size_t index;
  };
  std::vector<Item> items;
  for (std::size_t i = 0; i < in.attachments().size(); ++i)
    items.push_back({in.attachments()[i].offset, 1, i});
  for (std::size_t i = 0; i < in.metadata().size(); ++i)
    items.push_back({in.metadata()[i].offset, 2, i});
  for (const auto& c : in.chunks()) {
    if (c.valid) {
      ++report.chunks_kept;
    } else {
      ++report.chunks_dropped;
    }
  }
  std::sort(items.begin(), items.end(),
            [](const Item& a, const Item& b) { return a.offset < b.offset; });
  std::size_t next_item = 0;
  std::uint64_t current_group = UINT64_MAX;
  bool writing = true;
  auto emit_items_before = [&](std::uint64_t offset) {
    while (writing && next_item < items.size() && items[next_item].offset < offset) {
      const Item& it = items[next_item++];
      if (it.kind == 1) {
        writing = w.write_attachment(in.attachments()[it.index].attachment);
        report.attachments += writing ? 1 : 0;
      } else {
        writing = w.write_metadata(in.metadata()[it.index].metadata);
        report.metadata += writing ? 1 : 0;
      }
    }
  };
  in.for_each_message(Order::file, [&](const MessageRef& m) {
    if (m.record_offset != current_group) {
      writing = writing && w.flush();
      emit_items_before(m.record_offset);
      current_group = m.record_offset;
      if (options.progress && !options.progress(m.record_offset, in.file_size())) {
        report.stopped = true;
        return false;
      }
    }
    if (!writing) return false;
    writing = w.write_message(channel_ids[m.channel_id], m.sequence, m.log_time, m.publish_time,
                              m.data, 0);
    report.messages += writing ? 1 : 0;
    return writing;
  });
  if (writing) writing = w.flush();
  emit_items_before(UINT64_MAX);
  if (!w.close()) {
    report.error = "writing the recovered file failed: " + w.error().message;
    return report;
  }
  report.ok = writing;
  if (!writing) report.error = "writing the recovered file failed: " + w.error().message;
  return report;
}

RecoverReport recover_file(const std::string& in_path, const std::string& out_path,
                           const RecoverOptions& options) {
  if (in_path == out_path) {
    RecoverReport r;
    r.error = "recover: input and output must be different files";
    return r;
  }
  const Reader in = Reader::open_file(in_path, options.reader);
  std::string err;
  auto out = FileOutput::open(out_path, err, OpenMode::create_new);
  if (!out) {
    RecoverReport r;
    r.input_errors = in.errors();
    r.error = err;
    return r;
  }
  return recover(in, *out, options);
}

}  // namespace demtrack::mcap
