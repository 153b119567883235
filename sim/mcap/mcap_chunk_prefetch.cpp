#include "sim/mcap/mcap_chunk_prefetch.hpp"

#include <pthread.h>

#include <algorithm>

#include "sim/mcap/mcap_compression.hpp"
#include "sim/mcap/mcap_format.hpp"
#include "sim/mcap/mcap_records.hpp"

namespace demtrack::mcap {

ChunkPrefetch::ChunkPrefetch(std::span<const std::uint8_t> data, unsigned threads,
                             std::uint64_t max_chunk_bytes, std::uint64_t budget, bool crcs,
                             bool data_crc)
    : data_(data), max_chunk_bytes_(max_chunk_bytes), crcs_(crcs) {
  // The records as the scan will meet them when nothing is damaged; the
  // first anomaly ends the walk (the scan handles whatever follows).
  std::uint64_t pos = kMagic.size();
  std::uint64_t held = 0;
  while (data.size() >= kRecordPrefixSize && pos <= data.size() - kRecordPrefixSize) {
    const std::uint8_t op = data[pos];
    std::uint64_t len = 0;
    for (int i = 0; i < 8; ++i)
      len |= static_cast<std::uint64_t>(data[pos + 1 + static_cast<std::uint64_t>(i)]) << (8 * i);
    if (op == 0 || len > data.size() - pos - kRecordPrefixSize) break;
    if (op == static_cast<std::uint8_t>(Opcode::data_end)) {
      if (crcs && data_crc) {
        auto j = std::make_unique<Job>();
        j->pos = pos;
        j->data_crc = true;
        jobs_.push_back(std::move(j));
      }
      break;
    }
    if (op == static_cast<std::uint8_t>(Opcode::chunk)) {
      ChunkHeader h;
      std::span<const std::uint8_t> stored;
      const auto content = data.subspan(static_cast<std::size_t>(pos + kRecordPrefixSize),
                                        static_cast<std::size_t>(len));
      if (records::decode(content, h, stored) && h.uncompressed_size <= max_chunk_bytes &&
          h.uncompressed_size <= budget - held) {
        held += h.uncompressed_size;
        auto j = std::make_unique<Job>();
        j->pos = pos;
        j->stored = stored;
        j->compression = h.compression;
        j->uncompressed_size = h.uncompressed_size;
        jobs_.push_back(std::move(j));
      } else if (!data_crc) {
        // The budget is spent and no DataEnd job is wanted: walking on
        // would only page in the rest of a mapped file.
        break;
      }
    }
    pos += kRecordPrefixSize + len;
  }
  if (jobs_.size() < 2) return;
  const std::size_t helpers =
      std::min<std::size_t>(threads > 0 ? threads - 1 : 0, jobs_.size() - 1);
  for (std::size_t i = 0; i < helpers; ++i) helpers_.emplace_back([this] { help(); });
}

ChunkPrefetch::~ChunkPrefetch() {
  // Helpers stop at the end of the job list; nothing else is waited for.
  next_.store(jobs_.size());
  for (auto& t : helpers_) t.join();
}

void ChunkPrefetch::run(Job& j) const {
  if (j.data_crc) {
    j.crc_result = crc32(0, data_.data(), static_cast<std::size_t>(j.pos));
  } else {
    j.result.ok = decompress(j.compression, j.stored, j.uncompressed_size, max_chunk_bytes_,
                             j.result.records, j.result.error);
    if (j.result.ok && crcs_)
      j.result.crc = crc32(0, j.result.records.data(), j.result.records.size());
  }
  j.done.store(true, std::memory_order_release);
  j.done.notify_all();
}

void ChunkPrefetch::help() {
  pthread_setname_np(pthread_self(), "dt-chunks");  // for top -H, perf and gdb
  for (;;) {
    const std::size_t i = next_.fetch_add(1);
    if (i >= jobs_.size()) return;
    run(*jobs_[i]);
  }
}

void ChunkPrefetch::finish(std::size_t i) {
  Job& want = *jobs_[i];
  while (!want.done.load(std::memory_order_acquire)) {
    const std::size_t k = next_.fetch_add(1);
    if (k < jobs_.size()) {
      run(*jobs_[k]);
    } else {
      want.done.wait(false, std::memory_order_acquire);
    }
  }
}

ChunkPrefetch::Chunk* ChunkPrefetch::take(std::uint64_t pos) {
  while (cursor_ < jobs_.size() && (jobs_[cursor_]->pos < pos || jobs_[cursor_]->data_crc))
    ++cursor_;
  if (cursor_ >= jobs_.size() || jobs_[cursor_]->pos != pos) return nullptr;
  finish(cursor_);
  return &jobs_[cursor_++]->result;
}

std::optional<std::uint32_t> ChunkPrefetch::data_crc(std::uint64_t end) {
  if (jobs_.empty() || !jobs_.back()->data_crc || jobs_.back()->pos != end) return std::nullopt;
  finish(jobs_.size() - 1);
  return jobs_.back()->crc_result;
}

}  // namespace demtrack::mcap
