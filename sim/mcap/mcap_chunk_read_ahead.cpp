#include "sim/mcap/mcap_chunk_read_ahead.hpp"

#include <pthread.h>

#include <utility>

namespace demtrack::mcap {

ChunkReadAhead::ChunkReadAhead(const Reader& reader, std::vector<std::size_t> order,
                               std::size_t depth, bool check_crc)
    : reader_(reader), order_(std::move(order)), check_crc_(check_crc) {
  slots_.resize(depth > 0 ? depth : 1);
  if (depth > 0 && !order_.empty()) helper_ = std::thread([this] { help(); });
}

ChunkReadAhead::~ChunkReadAhead() {
  {
    const std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  helper_cv_.notify_one();
  if (helper_.joinable()) helper_.join();
}

bool ChunkReadAhead::work(std::size_t chunk, std::vector<std::uint8_t>& stored, Slot& slot) const {
  slot.error.clear();
  slot.ok = reader_.decompress_chunk(chunk, stored, slot.records, slot.error, check_crc_);
  return slot.ok;
}

void ChunkReadAhead::help() {
  pthread_setname_np(pthread_self(), "dt-read-ahead");  // for top -H, perf and gdb
  std::vector<std::uint8_t> stored;
  std::unique_lock lock(mutex_);
  const std::size_t depth = slots_.size();
  for (;;) {
    while (!stopping_ && claimed_ < order_.size() && claimed_ - taken_ >= depth) {
      helper_waiting_ = true;
      helper_cv_.wait(lock);
    }
    helper_waiting_ = false;
    if (stopping_ || claimed_ >= order_.size()) return;
    const std::size_t k = claimed_++;
    Slot& slot = slots_[k % depth];
    slot.state = State::running;
    lock.unlock();
    work(order_[k], stored, slot);
    lock.lock();
    slot.state = State::done;
    ++by_helper_;
    if (consumer_waiting_) consumer_cv_.notify_one();
  }
}

bool ChunkReadAhead::take(std::vector<std::uint8_t>& out, std::string& error) {
  std::unique_lock lock(mutex_);
  const std::size_t depth = slots_.size();
  const std::size_t k = taken_;
  if (k >= order_.size()) {
    error = "no chunk left to read ahead";
    return false;
  }
  Slot& slot = slots_[k % depth];
  if (k >= claimed_) {
    // Not started: doing it here is sooner than waking the helper for it.
    ++claimed_;
    slot.state = State::running;
    lock.unlock();
    work(order_[k], own_stored_, slot);
    lock.lock();
    slot.state = State::done;
  }
  while (slot.state != State::done) {
    consumer_waiting_ = true;
    consumer_cv_.wait(lock);
  }
  consumer_waiting_ = false;
  out.swap(slot.records);
  const bool ok = slot.ok;
  if (!ok) error = std::move(slot.error);
  slot.state = State::idle;
  ++taken_;
  // The helper waits on a full ring; woken when half of it is free, not
  // at every chunk (each wake is a futex call).
  if (helper_waiting_ && claimed_ - taken_ <= depth / 2) {
    helper_waiting_ = false;
    helper_cv_.notify_one();
  }
  return ok;
}

std::size_t ChunkReadAhead::done_by_helper() const {
  const std::lock_guard lock(mutex_);
  return by_helper_;
}

}  // namespace demtrack::mcap
