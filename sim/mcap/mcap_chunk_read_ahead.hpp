// Chunks read, decompressed and CRC-checked ahead of a MessageStream, on
// one helper thread.
//
// A streaming replay spends about half its time in pread, zstd and the
// CRC-32 of the chunks, work that depends on nothing but the chunk: a
// helper thread does it for the chunks the stream will load next, in the
// order it will load them, holding at most `depth` finished chunks, so the
// thread that parses and plays the messages only parses and plays. When
// the stream asks for a chunk the helper has not started (the helper not
// scheduled, on a busy machine), it does that chunk itself rather than
// wait; a chunk the helper is working on it waits for.
//
// The results are what Reader::decompress_chunk gives on the stream's own
// thread (the same function on the same bytes), so nothing downstream
// depends on whether the helper ran. Errors are returned, not recorded:
// the stream reports them, on its thread, as it did before.
// Memory: `depth` decompressed chunks and one stored one, whatever the
// file's length.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "sim/mcap/mcap_reader.hpp"

namespace demtrack::mcap {

class ChunkReadAhead {
 public:
  /// Chunks `order` (indexes into reader.chunks()) will be taken in that
  /// order. `reader` must outlive this object.
  ChunkReadAhead(const Reader& reader, std::vector<std::size_t> order, std::size_t depth,
                 bool check_crc);
  ~ChunkReadAhead();  ///< stops the helper (it finishes the chunk it is on)
  ChunkReadAhead(const ChunkReadAhead&) = delete;
  ChunkReadAhead& operator=(const ChunkReadAhead&) = delete;

  /// The next chunk of `order`: its records swapped into `out` (whose old
  /// buffer the helper reuses), true; or false with decompress_chunk's
  /// message in `error`. Called once per chunk of `order`, in order.
  bool take(std::vector<std::uint8_t>& out, std::string& error);
  /// Chunks the helper finished (the rest the caller did itself; for tests).
  std::size_t done_by_helper() const;

 private:
  enum class State : std::uint8_t { idle, running, done };
  struct Slot {
    State state = State::idle;
    bool ok = false;
    std::vector<std::uint8_t> records;
    std::string error;
  };

  void help();
  bool work(std::size_t chunk, std::vector<std::uint8_t>& stored, Slot& slot) const;

  const Reader& reader_;
  const std::vector<std::size_t> order_;
  const bool check_crc_;
  std::vector<Slot> slots_;  ///< job k in slots_[k % depth]

  mutable std::mutex mutex_;
  std::condition_variable helper_cv_;    ///< room in the ring, or stopping
  std::condition_variable consumer_cv_;  ///< a running job finished
  std::size_t claimed_ = 0;              ///< jobs started (by the helper or take())
  std::size_t taken_ = 0;                ///< jobs handed out by take()
  std::size_t by_helper_ = 0;
  bool helper_waiting_ = false;
  bool consumer_waiting_ = false;
  bool stopping_ = false;
  std::vector<std::uint8_t> own_stored_;  ///< take()'s buffer when it does a chunk itself
  std::thread helper_;
};

}  // namespace demtrack::mcap
