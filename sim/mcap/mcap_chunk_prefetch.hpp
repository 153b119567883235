// Chunk decompression and CRC checks for the reader's scan, spread over
// threads.
//
// Opening a recording is half decompression and CRC-32 (zstd, zlib), half
// parsing; the parse must run in file order on one thread, but every
// chunk decompresses on its own. ChunkPrefetch walks the data section's
// record prefixes once (no validation beyond what finding the records
// needs), then helper threads and the scan itself take the chunks in file
// order: when the scan reaches a chunk that no thread has started, it does
// it itself, so the scan never waits for a chunk it could be working on.
// The data section's CRC (DataEnd) is one more job.
//
// The results are what Reader's serial path computes (the same
// decompress() and crc32 on the same bytes), so the reader's output does
// not depend on the thread count. Memory: only chunks whose declared
// uncompressed sizes fit in `budget` together are prefetched (the reader
// passes its retention budget, so no more is held than it keeps anyway);
// the rest, and chunks the pre-pass did not find (after damage), are left
// to the scan.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <thread>
#include <vector>

namespace demtrack::mcap {

class ChunkPrefetch {
 public:
  struct Chunk {
    std::vector<std::uint8_t> records;  ///< decompressed (when ok)
    bool ok = false;
    std::string error;      ///< decompress()'s message when not ok
    std::uint32_t crc = 0;  ///< crc32 of records (when ok and CRCs are checked)
  };

  /// Starts `threads` − 1 helper threads (none for fewer than two jobs).
  /// `data` must outlive this object. `data_crc` false: no DataEnd CRC job
  /// (the reader of a mapped file computes it as it scans, so the whole
  /// file is never paged in at once).
  ChunkPrefetch(std::span<const std::uint8_t> data, unsigned threads, std::uint64_t max_chunk_bytes,
                std::uint64_t budget, bool crcs, bool data_crc = true);
  ~ChunkPrefetch();
  ChunkPrefetch(const ChunkPrefetch&) = delete;
  ChunkPrefetch& operator=(const ChunkPrefetch&) = delete;

  /// The chunk record at file offset `pos`, decompressed (waiting for a
  /// helper, or doing it on this thread), or nullptr when it was not
  /// prefetched. Each chunk can be taken once; offsets rise call to call.
  Chunk* take(std::uint64_t pos);
  /// crc32 of data[0, end) when the pre-pass found the DataEnd record at
  /// `end`, else nullopt.
  std::optional<std::uint32_t> data_crc(std::uint64_t end);

 private:
  struct Job {
    std::uint64_t pos = 0;  ///< record offset
    std::span<const std::uint8_t> stored;
    std::string compression;
    std::uint64_t uncompressed_size = 0;
    bool data_crc = false;  ///< the DataEnd CRC over [0, pos) instead of a chunk
    Chunk result;
    std::uint32_t crc_result = 0;
    std::atomic<bool> done{false};
  };

  void run(Job& j) const;
  void help();
  /// Returns once job i is done (running jobs itself while it waits).
  void finish(std::size_t i);

  std::span<const std::uint8_t> data_;
  std::uint64_t max_chunk_bytes_;
  bool crcs_;
  std::vector<std::unique_ptr<Job>> jobs_;
  std::size_t cursor_ = 0;  ///< the scan's position in jobs_ (take() calls rise)
  std::atomic<std::size_t> next_{0};
  std::vector<std::thread> helpers_;
};

}  // namespace demtrack::mcap
