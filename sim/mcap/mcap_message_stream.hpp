// Pull iteration over a Reader's messages with chunks read on demand: what
// a streaming reader's for_each_message runs (sim/mcap/mcap_reader.hpp),
// usable directly by a consumer that takes one message at a time (replay).
//
// Order::log_time is a k-way merge: the chunks are taken in order of their
// first log time (chunk header / chunk index), each decompressed when the
// merge reaches that time, its messages sorted by log time (stable), and
// the next message is the earliest head of the chunks loaded, ties broken
// by file position — the order of a stable sort of the whole file by log
// time, which the indexed reader gives. A chunk is dropped after its last
// message, so memory is the chunks that overlap in time (one or two for a
// recorder's file), whatever the length. Order::file delivers chunk after
// chunk in file order, messages outside chunks between them.
//
// A channel filter (the third constructor) delivers the messages of some
// channels only, in the same order as the unfiltered stream gives them:
// chunks whose message indexes name none of the channels
// (ChunkInfo::channel_mask) are neither read nor decompressed, the rest
// are read as above. Damage in a chunk skipped so is not found.
//
// Chunks that fail (decompression, CRC, parse) are skipped whole and the
// failure added to the reader's errors. Deterministic; the Reader must
// outlive the stream; not thread-safe.
//
// With ReaderOptions::threads ≥ 2 (capped by the machine's hardware
// threads), the chunks the merge will load are read, decompressed and
// CRC-checked ahead on a helper thread (sim/mcap/mcap_chunk_read_ahead.hpp),
// a few at a time; the messages and errors are the same either way.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "sim/mcap/mcap_reader.hpp"

namespace demtrack::mcap {

class ChunkReadAhead;

class MessageStream {
 public:
  /// Every readable message of `reader` in `order`.
  MessageStream(const Reader& reader, Order order);
  /// The messages on `channels` (channel ids) only, in `order`.
  MessageStream(const Reader& reader, Order order, std::span<const std::uint16_t> channels);
  /// The messages of chunk `chunk` of reader.chunks() only, in record order.
  MessageStream(const Reader& reader, std::size_t chunk);

  /// The next message, or nullptr at the end. What it points at (data
  /// included) stays valid until the next call.
  const MessageRef* next();
  ~MessageStream();
  MessageStream(const MessageStream&) = delete;
  MessageStream& operator=(const MessageStream&) = delete;

  /// Decompressed chunks held now (for tests of the merge's memory).
  std::size_t chunks_held() const { return runs_.size(); }
  /// Chunks read ahead on the helper thread so far (0 without one; for tests).
  std::size_t chunks_read_ahead() const;
  /// Chunks this stream will load in all (a channel filter leaves some out).
  std::size_t chunks_to_load() const { return pending_.size(); }

  /// A message to deliver. In a chunk's run, load() decoded its header
  /// already (the fields below), so deliver() does not parse it again;
  /// a loose message is decoded when delivered (its bytes are the file's).
  struct Item {
    std::uint64_t log_time = 0;
    std::uint64_t offset = 0;  ///< record offset in the run's records (loose: in the file)
    std::uint64_t publish_time = 0;
    std::uint32_t sequence = 0;
    std::uint64_t data_size = 0;  ///< the data follows the record's fixed header
    std::uint16_t channel_id = 0;
  };

 private:
  struct Run {
    static constexpr std::size_t kLoose = static_cast<std::size_t>(-1);
    std::size_t chunk = kLoose;  ///< index in reader.chunks(), or kLoose
    std::uint64_t file_offset = 0;
    std::shared_ptr<const std::vector<std::uint8_t>> retained;
    std::vector<std::uint8_t> owned;
    std::span<const std::uint8_t> records;  ///< retained, owned, or the file (loose)
    std::vector<Item> items;
    std::size_t pos = 0;
    /// File position of item i (ties between runs go to the earlier one).
    std::uint64_t key(std::size_t i) const {
      return chunk == kLoose ? items[i].offset : file_offset;
    }
  };

  /// Decompresses and parses chunk i into `run`; false (error recorded)
  /// when it cannot be read, or has no messages.
  bool load(std::size_t chunk, Run& run, bool sort);
  const MessageRef* deliver(Run& run);
  void drop_exhausted();

  const Reader* reader_;
  Order order_;
  std::vector<std::size_t> pending_;  ///< chunks in the order they are loaded
  std::size_t next_pending_ = 0;
  std::vector<Run> runs_;  ///< loaded, not yet exhausted (loose messages too)
  std::vector<std::vector<std::uint8_t>> spare_;  ///< dropped chunks' buffers, reused
  std::vector<std::vector<Item>> spare_items_;    ///< and their message lists
  bool loose_loaded_ = false;
  MessageRef current_;
  /// reader.channels() by id (null: undefined), looked up once per message.
  std::vector<const Channel*> channel_of_;
  void index_channels();
  /// The constructors' common part (after the filter, if any, is set).
  void start(Order order);
  /// Channel filter: wanted_[id] for the ids delivered (empty: all), and
  /// their ChunkInfo::channel_bit()s.
  std::vector<bool> wanted_;
  std::uint64_t wanted_mask_ = ChunkInfo::kAnyChannel;
  bool wanted(std::uint16_t id) const {
    return wanted_.empty() || (id < wanted_.size() && wanted_[id]);
  }
  bool check_crc_ = false;  ///< chunks' CRCs checked when loaded (no scan checked them)
  /// The chunks of pending_ not retained by the reader, read ahead (or null).
  std::unique_ptr<ChunkReadAhead> read_ahead_;
};

/// The latest log time among the messages `wanted` accepts, or nullopt
/// when it accepts none: the chunks are read latest-ending first, until no
/// chunk left can hold a later message (one or two chunks for a recorder's
/// file), and messages outside chunks are all looked at. `wanted` is asked
/// only about messages later than the latest accepted so far.
std::optional<std::uint64_t> last_log_time(const Reader& reader,
                                           const std::function<bool(const MessageRef&)>& wanted);

}  // namespace demtrack::mcap
