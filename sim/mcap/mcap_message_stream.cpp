#include "sim/mcap/mcap_message_stream.hpp"

#include <algorithm>
#include <string>
#include <utility>

#include "sim/mcap/mcap_records.hpp"

namespace demtrack::mcap {

namespace {

using bytes::le64;

bool earlier(const MessageStream::Item& a, const MessageStream::Item& b) {
  return a.log_time < b.log_time;
}

}  // namespace

MessageStream::MessageStream(const Reader& reader, Order order) : reader_(&reader), order_(order) {
  const auto& chunks = reader.chunks_;
  for (std::size_t i = 0; i < chunks.size(); ++i)
    if (chunks[i].valid) pending_.push_back(i);
  if (order == Order::log_time) {
    std::stable_sort(pending_.begin(), pending_.end(), [&](std::size_t a, std::size_t b) {
      const auto ta = chunks[a].header.message_start_time;
      const auto tb = chunks[b].header.message_start_time;
      return ta != tb ? ta < tb : chunks[a].offset < chunks[b].offset;
    });
  } else {
    std::stable_sort(pending_.begin(), pending_.end(), [&](std::size_t a, std::size_t b) {
      return chunks[a].offset < chunks[b].offset;
    });
  }
  // Messages outside chunks (a streaming reader lists only those).
  Run loose;
  loose.records = reader.data_;
  for (const Reader::Located& m : reader.messages_)
    if (m.chunk == Reader::kNoChunk) loose.items.push_back({m.log_time, m.offset});
  if (order == Order::log_time && !std::is_sorted(loose.items.begin(), loose.items.end(), earlier))
    std::stable_sort(loose.items.begin(), loose.items.end(), earlier);
  if (!loose.items.empty()) runs_.push_back(std::move(loose));
}

MessageStream::MessageStream(const Reader& reader, std::size_t chunk)
    : reader_(&reader), order_(Order::file) {
  if (chunk < reader.chunks_.size() && reader.chunks_[chunk].valid) pending_.push_back(chunk);
}

bool MessageStream::load(std::size_t i, Run& run, bool sort) {
  const Reader& r = *reader_;
  const ChunkInfo& c = r.chunks_[i];
  run.chunk = i;
  run.file_offset = c.offset;
  const auto fail = [&](ReadErrorKind kind, const std::string& why) {
    if (r.chunk_errors_reported_.insert(i).second) r.error(kind, c.offset, why);
    if (!run.owned.empty() || run.owned.capacity() > 0) spare_.push_back(std::move(run.owned));
    return false;
  };
  if (auto kept = r.retained_chunk(i)) {
    run.retained = std::move(kept);
    run.records = *run.retained;
  } else {
    if (!spare_.empty()) {
      run.owned = std::move(spare_.back());
      spare_.pop_back();
    }
    std::string why;
    // A scan checked the CRC of every chunk it kept; from the summary, no one has.
    const bool check_crc = r.options_.validate_crcs && !r.data_scanned_;
    if (!r.decompress_chunk(i, run.owned, why, check_crc))
      return fail(why.starts_with("chunk CRC") ? ReadErrorKind::bad_crc : ReadErrorKind::bad_chunk,
                  "chunk: " + why);
    run.records = run.owned;
  }
  const auto recs = run.records;
  std::uint64_t p = 0;
  std::uint64_t min_t = UINT64_MAX;
  std::uint64_t max_t = 0;
  while (p < recs.size()) {
    if (recs.size() - p < kRecordPrefixSize)
      return fail(
          ReadErrorKind::bad_chunk,
          "chunk records end inside a record prefix at records offset " + std::to_string(p));
    const std::uint8_t op = recs[p];
    const std::uint64_t len = le64(recs, p + 1);
    if (len > recs.size() - p - kRecordPrefixSize)
      return fail(ReadErrorKind::bad_chunk, "record at records offset " + std::to_string(p) +
                                                " declares bytes beyond the chunk's records");
    if (op == static_cast<std::uint8_t>(Opcode::message)) {
      records::MessageView m;
      if (!records::decode(recs.subspan(static_cast<std::size_t>(p + kRecordPrefixSize),
                                        static_cast<std::size_t>(len)),
                           m))
        return fail(ReadErrorKind::bad_chunk,
                    "message at records offset " + std::to_string(p) + " shorter than its header");
      if (r.channels_.count(m.channel_id) == 0) {
        if (r.chunk_errors_reported_.insert(i).second)
          r.error(ReadErrorKind::unknown_channel, c.offset,
                  "message on undefined channel " + std::to_string(m.channel_id) + " at offset " +
                      std::to_string(p) + " in the chunk");
      } else {
        run.items.push_back({m.log_time, p});
        min_t = std::min(min_t, m.log_time);
        max_t = std::max(max_t, m.log_time);
      }
    } else if (op < 0x80 && op != static_cast<std::uint8_t>(Opcode::schema) &&
               op != static_cast<std::uint8_t>(Opcode::channel)) {
      return fail(ReadErrorKind::bad_chunk, "record of opcode " + std::to_string(op) +
                                                " inside a chunk at records offset " +
                                                std::to_string(p));
    }
    p += kRecordPrefixSize + len;
  }
  if (!r.data_scanned_ && !run.items.empty() &&
      (c.header.message_start_time != min_t || c.header.message_end_time != max_t) &&
      r.chunk_errors_reported_.insert(i).second) {
    r.error(ReadErrorKind::bad_index, c.offset,
            "chunk index declares log times " + std::to_string(c.header.message_start_time) + ".." +
                std::to_string(c.header.message_end_time) + ", its messages span " +
                std::to_string(min_t) + ".." + std::to_string(max_t));
  }
  if (sort && !std::is_sorted(run.items.begin(), run.items.end(), earlier))
    std::stable_sort(run.items.begin(), run.items.end(), earlier);
  if (run.items.empty()) {
    if (run.owned.capacity() > 0) spare_.push_back(std::move(run.owned));
    return false;
  }
  return true;
}

void MessageStream::drop_exhausted() {
  for (std::size_t k = 0; k < runs_.size();) {
    if (runs_[k].pos < runs_[k].items.size()) {
      ++k;
      continue;
    }
    if (runs_[k].owned.capacity() > 0) spare_.push_back(std::move(runs_[k].owned));
    runs_.erase(runs_.begin() + static_cast<std::ptrdiff_t>(k));
  }
}

const MessageRef* MessageStream::deliver(Run& run) {
  const Item& item = run.items[run.pos++];
  const auto record = run.records.subspan(static_cast<std::size_t>(item.offset));
  const std::uint64_t len = le64(record, 1);
  records::MessageView mv;
  records::decode(record.subspan(kRecordPrefixSize, static_cast<std::size_t>(len)), mv);
  current_.channel_id = mv.channel_id;
  current_.sequence = mv.sequence;
  current_.log_time = mv.log_time;
  current_.publish_time = mv.publish_time;
  current_.data = mv.data;
  current_.channel = &reader_->channels_.at(mv.channel_id);
  current_.in_chunk = run.chunk != Run::kLoose;
  current_.record_offset = current_.in_chunk ? run.file_offset : item.offset;
  current_.chunk = current_.in_chunk ? run.chunk : 0;
  return &current_;
}

const MessageRef* MessageStream::next() {
  drop_exhausted();  // the message returned last is no longer used
  const auto& chunks = reader_->chunks_;
  for (;;) {
    // The earliest head among the runs loaded: by log time (log-time
    // order) or not at all (file order), then by file position.
    Run* best = nullptr;
    bool chunk_loaded = false;
    for (Run& run : runs_) {
      chunk_loaded = chunk_loaded || run.chunk != Run::kLoose;
      if (!best) {
        best = &run;
        continue;
      }
      const Item& a = run.items[run.pos];
      const Item& b = best->items[best->pos];
      const bool by_time = order_ == Order::log_time && a.log_time != b.log_time;
      if (by_time
              ? a.log_time < b.log_time
              : std::pair(run.key(run.pos), a.offset) < std::pair(best->key(best->pos), b.offset))
        best = &run;
    }
    if (next_pending_ < pending_.size()) {
      const ChunkInfo& c = chunks[pending_[next_pending_]];
      // Log time: a chunk may hold a message due before the best head (or
      // at its time, earlier in the file) once the merge reaches its start.
      // File order: one chunk at a time.
      const bool due = order_ == Order::log_time
                           ? !best || c.header.message_start_time <= best->items[best->pos].log_time
                           : !chunk_loaded;
      if (due) {
        Run run;
        if (load(pending_[next_pending_++], run, order_ == Order::log_time))
          runs_.push_back(std::move(run));
        continue;
      }
    }
    if (!best) return nullptr;
    return deliver(*best);
  }
}

}  // namespace demtrack::mcap
