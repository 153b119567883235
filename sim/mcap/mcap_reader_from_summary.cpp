// Reader::open_from_summary: a streaming reader's way in to a finished
// file (sim/mcap/mcap_reader.hpp, "Streaming"). The footer names the
// summary; the summary's chunk indexes say where every chunk is, so the
// data section is walked record by record only between chunks (header,
// schemas, channels, attachments, metadata, messages outside chunks,
// DataEnd) and the chunks are left for iteration to decompress. Anything
// that does not add up (no footer, a summary that does not parse or fails
// its CRC, no chunk indexes or statistics, a record between chunks that
// does not fit) leaves the reader as it was, and the caller scans instead,
// which reports the damage with its offsets.
#include <algorithm>
#include <cstdint>

#include "sim/mcap/mcap_reader.hpp"
#include "sim/mcap/mcap_records.hpp"

namespace demtrack::mcap {

namespace {

using bytes::le64;

bool magic_at(std::span<const std::uint8_t> data, std::uint64_t at) {
  return at + kMagic.size() <= data.size() &&
         std::equal(kMagic.begin(), kMagic.end(), data.begin() + static_cast<std::ptrdiff_t>(at));
}

}  // namespace

bool Reader::open_from_summary() {
  const std::uint64_t size = data_.size();
  if (size < kMagic.size() + kRecordPrefixSize + kFooterTailSize ||
      !magic_at(data_, size - kMagic.size()))
    return false;
  const std::uint64_t footer_at = size - kFooterTailSize;
  if (data_[footer_at] != static_cast<std::uint8_t>(Opcode::footer) ||
      le64(data_, footer_at + 1) != kFooterContentSize)
    return false;
  Footer f;
  if (!records::decode(data_.subspan(static_cast<std::size_t>(footer_at + kRecordPrefixSize),
                                     kFooterContentSize),
                       f) ||
      f.summary_start <= kMagic.size() || f.summary_start >= footer_at)
    return false;

  const auto give_up = [&] {
    errors_.clear();
    error_counts_ = {};
    error_total_ = 0;
    warnings_.clear();
    warning_counts_ = {};
    warning_total_ = 0;
    summary_.reset();
    summary_chunks_ = {};
    schemas_.clear();
    channels_.clear();
    attachments_.clear();
    metadata_.clear();
    messages_.clear();
    scanned_ = {};
    header_ = {};
    data_end_found_ = false;
    data_end_next_ = 0;
    return false;
  };
  // read_summary() checks the summary starts where the data section ends;
  // here the footer is taken at its word, and the walk below checks it.
  data_end_next_ = f.summary_start;
  read_summary();
  if (error_total_ > 0 || !summary_ || summary_->chunk_index_count == 0 || !summary_->statistics)
    return give_up();
  std::sort(summary_chunks_.begin(), summary_chunks_.end(),
            [](const ChunkInfo& a, const ChunkInfo& b) { return a.offset < b.offset; });
  for (const Schema& x : summary_->schemas) add_schema(f.summary_start, x);
  for (const Channel& x : summary_->channels) add_channel(f.summary_start, x);
  read_between_chunks(kMagic.size(), f.summary_start);
  if (error_total_ > 0 || !data_end_found_) return give_up();
  from_summary_ = true;
  chunks_ = std::move(summary_chunks_);  // reserved to its size: no copy to shrink it
  summary_chunks_ = {};
  // The summary was read once through the mapping (an hour's is 25 MB of
  // chunk indexes): its pages need not stay resident.
  release_range(f.summary_start, size - f.summary_start);
  scanned_ = *summary_->statistics;
  valid_end_ = size;
  return true;
}

void Reader::read_between_chunks(std::uint64_t from, std::uint64_t to) {
  std::uint64_t pos = from;
  std::size_t next_chunk = 0;
  while (pos < to) {
    while (next_chunk < summary_chunks_.size() && summary_chunks_[next_chunk].offset < pos)
      ++next_chunk;  // overlaps what was read: the scan will say so
    if (next_chunk < summary_chunks_.size() && summary_chunks_[next_chunk].offset == pos) {
      const ChunkInfo& c = summary_chunks_[next_chunk++];
      pos += c.length + c.message_index_length;  // the indexes say so; a wrong jump fails below
      continue;
    }
    if (to - pos < kRecordPrefixSize) {
      error(ReadErrorKind::truncated, pos, "data section ends inside a record prefix");
      return;
    }
    const std::uint8_t op = data_[pos];
    const std::uint64_t len = le64(data_, pos + 1);
    if (op == 0x00 || len > to - pos - kRecordPrefixSize) {
      error(ReadErrorKind::bad_record, pos, "record between chunks does not fit");
      return;
    }
    const auto content = data_.subspan(static_cast<std::size_t>(pos + kRecordPrefixSize),
                                       static_cast<std::size_t>(len));
    switch (static_cast<Opcode>(op)) {
      case Opcode::chunk:
        error(ReadErrorKind::bad_index, pos, "chunk missing from the summary's chunk indexes");
        return;
      case Opcode::message_index: break;  // of a chunk; iteration needs none
      case Opcode::data_end:
        // Its CRC covers the whole data section: checked only by a scan.
        data_end_found_ = pos + kRecordPrefixSize + len == to;
        if (!data_end_found_) error(ReadErrorKind::bad_index, pos, "data end before the summary");
        return;
      default: scan_record(pos, op, content); break;
    }
    pos += kRecordPrefixSize + len;
  }
}

}  // namespace demtrack::mcap
