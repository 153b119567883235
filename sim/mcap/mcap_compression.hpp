// Chunk compression for MCAP: zstd (libzstd) and lz4 (liblz4, the LZ4
// *frame* format, as MCAP's registry specifies). Deterministic: the same
// input and level give the same bytes (single-threaded, no dictionaries).
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "sim/mcap/mcap_format.hpp"

namespace demtrack::mcap {

/// Compresses chunk records; keeps its library contexts between calls so
/// closing a chunk allocates nothing in steady state.
class Compressor {
 public:
  /// `level`: zstd level (1..19; 0 = zstd default) or lz4 compression
  /// level (0 = fast); ignored for `none`.
  Compressor(Compression c, int level);
  ~Compressor();
  Compressor(const Compressor&) = delete;
  Compressor& operator=(const Compressor&) = delete;

  Compression compression() const { return compression_; }
  /// Replaces `out` with the compressed form of `in`. False (with a
  /// message in `error`) only if the library fails.
  bool compress(std::span<const std::uint8_t> in, std::vector<std::uint8_t>& out,
                std::string& error);

 private:
  struct Contexts;
  Compression compression_;
  int level_;
  std::unique_ptr<Contexts> ctx_;
};

/// Decompresses a chunk's records stored with `compression` ("", "zstd",
/// "lz4") into `out`, which must come out exactly `uncompressed_size`
/// bytes. Refuses (before allocating) sizes above `max_size`. False with a
/// specific message in `error` for an unknown compression name, a size
/// mismatch or a corrupt stream.
bool decompress(std::string_view compression, std::span<const std::uint8_t> in,
                std::uint64_t uncompressed_size, std::uint64_t max_size,
                std::vector<std::uint8_t>& out, std::string& error);

}  // namespace demtrack::mcap
