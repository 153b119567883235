#include "sim/mcap/mcap_message_stream.hpp"

#include <algorithm>
#include <string>
#include <thread>
#include <utility>

#include "sim/mcap/mcap_chunk_read_ahead.hpp"
#include "sim/mcap/mcap_records.hpp"

namespace demtrack::mcap {

namespace {

using bytes::le64;

// A Message record's fixed fields (channel id u16, sequence u32, log and
// publish times u64), before its data.
constexpr std::uint64_t kMessageHeaderSize = 2 + 4 + 8 + 8;
struct MessageHeader {
  std::uint16_t channel_id;
  std::uint32_t sequence;
  std::uint64_t log_time;
  std::uint64_t publish_time;
  std::uint64_t data_size;
};

// The little-endian T at `at`; the caller has checked the bounds.
template <typename T>
T little_endian(std::span<const std::uint8_t> data, std::uint64_t at) {
  T v = 0;
  for (std::size_t i = 0; i < sizeof(T); ++i)
    v = static_cast<T>(v | static_cast<T>(static_cast<T>(data[at + i]) << (8 * i)));
  return v;
}

bool earlier(const MessageStream::Item& a, const MessageStream::Item& b) {
  return a.log_time < b.log_time;
}

// Finished chunks the read-ahead may hold: enough to ride out the
// helper's scheduling on a busy machine. Each time the ring fills, the
// helper sleeps until half of it is free (a futex wait and a wake), so
// small chunks get a deeper ring: a recorder's chunks (about 8 KiB
// uncompressed, 70,000 of them in an hour's packets) 64, in half a MiB;
// chunks of a MiB or more keep the 8 they always had.
constexpr std::size_t kReadAheadChunks = 8;
constexpr std::size_t kReadAheadChunksMax = 64;
constexpr std::uint64_t kReadAheadBytes = std::uint64_t{1} << 20;

// The ring's depth for chunks whose largest holds `largest` bytes uncompressed.
std::size_t read_ahead_depth(std::uint64_t largest) {
  const std::uint64_t fit = kReadAheadBytes / std::max<std::uint64_t>(largest, 1);
  return static_cast<std::size_t>(
      std::clamp<std::uint64_t>(fit, kReadAheadChunks, kReadAheadChunksMax));
}

}  // namespace

void MessageStream::index_channels() {
  const auto& channels = reader_->channels_;
  if (channels.empty()) return;
  channel_of_.assign(static_cast<std::size_t>(channels.rbegin()->first) + 1, nullptr);
  for (const auto& [id, ch] : channels) channel_of_[id] = &ch;
}

MessageStream::MessageStream(const Reader& reader, Order order) : reader_(&reader), order_(order) {
  index_channels();
  start(order);
}

MessageStream::MessageStream(const Reader& reader, Order order,
                             std::span<const std::uint16_t> channels)
    : reader_(&reader), order_(order) {
  index_channels();
  wanted_mask_ = 0;
  for (const std::uint16_t id : channels) {
    if (id >= wanted_.size()) wanted_.resize(static_cast<std::size_t>(id) + 1, false);
    wanted_[id] = true;
    wanted_mask_ |= ChunkInfo::channel_bit(id);
  }
  // No channel at all: an empty filter would mean "every channel".
  if (wanted_.empty()) wanted_.push_back(false);
  start(order);
}

void MessageStream::start(Order order) {
  const Reader& reader = *reader_;
  const auto& chunks = reader.chunks_;
  for (std::size_t i = 0; i < chunks.size(); ++i)
    if (chunks[i].valid && (chunks[i].channel_mask & wanted_mask_) != 0) pending_.push_back(i);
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
    if (m.chunk == Reader::kNoChunk && wanted(m.channel_id))
      loose.items.push_back({m.log_time, m.offset});
  if (order == Order::log_time && !std::is_sorted(loose.items.begin(), loose.items.end(), earlier))
    std::stable_sort(loose.items.begin(), loose.items.end(), earlier);
  if (!loose.items.empty()) runs_.push_back(std::move(loose));
  // A scan checked the CRC of every chunk it kept; from the summary, no one has.
  check_crc_ = reader.options_.validate_crcs && !reader.data_scanned_;
  const unsigned threads =
      std::min(reader.options_.threads, std::max(1U, std::thread::hardware_concurrency()));
  if (threads >= 2 && pending_.size() >= 2) {
    std::vector<std::size_t> to_read;
    std::uint64_t largest = 0;
    for (const std::size_t i : pending_) {
      if (reader.retained_chunk(i)) continue;
      to_read.push_back(i);
      largest = std::max(largest, chunks[i].header.uncompressed_size);
    }
    if (to_read.size() >= 2)
      read_ahead_ = std::make_unique<ChunkReadAhead>(reader, std::move(to_read),
                                                     read_ahead_depth(largest), check_crc_);
  }
}

MessageStream::~MessageStream() = default;

std::size_t MessageStream::chunks_read_ahead() const {
  return read_ahead_ ? read_ahead_->done_by_helper() : 0;
}

MessageStream::MessageStream(const Reader& reader, std::size_t chunk)
    : reader_(&reader), order_(Order::file) {
  index_channels();
  if (chunk < reader.chunks_.size() && reader.chunks_[chunk].valid) pending_.push_back(chunk);
  check_crc_ = reader.options_.validate_crcs && !reader.data_scanned_;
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
    const bool read = read_ahead_ ? read_ahead_->take(run.owned, why)
                                  : r.decompress_chunk(i, run.owned, why, check_crc_);
    if (!read)
      return fail(why.starts_with("chunk CRC") ? ReadErrorKind::bad_crc : ReadErrorKind::bad_chunk,
                  "chunk: " + why);
    run.records = run.owned;
  }
  if (!spare_items_.empty()) {
    run.items = std::move(spare_items_.back());
    spare_items_.pop_back();
    run.items.clear();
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
      // The fixed header read in place (the hot loop of a replay): what
      // records::decode gives, without its generic field walk.
      if (len < kMessageHeaderSize)
        return fail(ReadErrorKind::bad_chunk,
                    "message at records offset " + std::to_string(p) + " shorter than its header");
      const std::uint64_t at = p + kRecordPrefixSize;
      const MessageHeader m{little_endian<std::uint16_t>(recs, at),
                            little_endian<std::uint32_t>(recs, at + 2),
                            little_endian<std::uint64_t>(recs, at + 6),
                            little_endian<std::uint64_t>(recs, at + 14), len - kMessageHeaderSize};
      if (m.channel_id >= channel_of_.size() || channel_of_[m.channel_id] == nullptr) {
        if (r.chunk_errors_reported_.insert(i).second)
          r.error(ReadErrorKind::unknown_channel, c.offset,
                  "message on undefined channel " + std::to_string(m.channel_id) + " at offset " +
                      std::to_string(p) + " in the chunk");
      } else {
        if (wanted(m.channel_id))
          run.items.push_back(
              {m.log_time, p, m.publish_time, m.sequence, m.data_size, m.channel_id});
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
  if (!r.data_scanned_ && min_t <= max_t &&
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
    if (run.items.capacity() > 0) spare_items_.push_back(std::move(run.items));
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
    if (runs_[k].items.capacity() > 0) spare_items_.push_back(std::move(runs_[k].items));
    runs_.erase(runs_.begin() + static_cast<std::ptrdiff_t>(k));
  }
}

const MessageRef* MessageStream::deliver(Run& run) {
  const Item& item = run.items[run.pos++];
  const auto record = run.records.subspan(static_cast<std::size_t>(item.offset));
  current_.in_chunk = run.chunk != Run::kLoose;
  if (current_.in_chunk) {
    // load() decoded and bounds-checked the header: the data ends the record.
    const std::size_t body = kRecordPrefixSize + kMessageHeaderSize;
    current_.channel_id = item.channel_id;
    current_.sequence = item.sequence;
    current_.log_time = item.log_time;
    current_.publish_time = item.publish_time;
    current_.data = record.subspan(body, static_cast<std::size_t>(item.data_size));
  } else {
    const std::uint64_t len = le64(record, 1);
    records::MessageView mv;
    records::decode(record.subspan(kRecordPrefixSize, static_cast<std::size_t>(len)), mv);
    current_.channel_id = mv.channel_id;
    current_.sequence = mv.sequence;
    current_.log_time = mv.log_time;
    current_.publish_time = mv.publish_time;
    current_.data = mv.data;
  }
  current_.channel = channel_of_[current_.channel_id];  // load() kept only defined channels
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

std::optional<std::uint64_t> last_log_time(const Reader& r,
                                           const std::function<bool(const MessageRef&)>& wanted) {
  std::vector<std::size_t> order;
  for (std::size_t i = 0; i < r.chunks().size(); ++i)
    if (r.chunks()[i].valid) order.push_back(i);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return r.chunks()[a].header.message_end_time > r.chunks()[b].header.message_end_time;
  });
  std::optional<std::uint64_t> last;
  const auto consider = [&](const MessageRef& m) {
    if ((!last || m.log_time > *last) && wanted(m)) last = m.log_time;
    return true;
  };
  for (const std::size_t i : order) {
    if (last && r.chunks()[i].header.message_end_time < *last) break;
    r.for_each_message_in_chunk(i, consider);
  }
  // Messages outside chunks (other writers' files): all looked at.
  if (r.messages_outside_chunks() > 0) r.for_each_message(Order::file, consider);
  return last;
}

}  // namespace demtrack::mcap
