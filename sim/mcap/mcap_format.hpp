// MCAP container format, version 0: opcodes, the magic and one plain
// struct per record (https://mcap.dev/spec). Our own implementation of the
// public specification; no third-party MCAP code.
//
// Byte layout reminders (all integers little-endian):
//   file    = magic header data-section [summary] [summary-offsets] footer magic
//   record  = opcode:u8 content_length:u64 content
//   String  = u32 byte length + UTF-8;  Map/Array = u32 byte length + entries
//   Timestamp = u64 ns. demtrack writes CLOCK_MONOTONIC ns (boot epoch).
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace demtrack::mcap {

/// The 8 bytes every MCAP file starts and ends with ("\x89MCAP0\r\n").
inline constexpr std::array<std::uint8_t, 8> kMagic = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};

/// opcode (1) + content length (8).
inline constexpr std::uint64_t kRecordPrefixSize = 9;

enum class Opcode : std::uint8_t {
  header = 0x01,
  footer = 0x02,
  schema = 0x03,
  channel = 0x04,
  message = 0x05,
  chunk = 0x06,
  message_index = 0x07,
  chunk_index = 0x08,
  attachment = 0x09,
  attachment_index = 0x0A,
  statistics = 0x0B,
  metadata = 0x0C,
  metadata_index = 0x0D,
  summary_offset = 0x0E,
  data_end = 0x0F,
};

/// Printable record name ("chunk", "message_index", ...; "unknown" else).
std::string_view to_string(Opcode op);

/// Content length of a Footer record (summary_start, summary_offset_start, crc).
inline constexpr std::uint64_t kFooterContentSize = 8 + 8 + 4;
/// Footer record plus trailing magic: the fixed-size tail of a complete file.
inline constexpr std::uint64_t kFooterTailSize =
    kRecordPrefixSize + kFooterContentSize + kMagic.size();

/// Chunk compression. Names on disk: "", "zstd", "lz4" (LZ4 frame format).
enum class Compression : std::uint8_t { none = 0, zstd = 1, lz4 = 2 };
std::string_view to_string(Compression c);

/// Channel and record metadata: sorted, so files are deterministic.
using StringMap = std::map<std::string, std::string>;

struct Header {
  std::string profile;  ///< "" or a well-known/custom profile name
  std::string library;  ///< writer name and version
};

struct Footer {
  std::uint64_t summary_start = 0;         ///< file offset of the summary section, 0 if none
  std::uint64_t summary_offset_start = 0;  ///< file offset of the summary offset section, 0 if none
  std::uint32_t summary_crc =
      0;  ///< CRC32 from summary_start through summary_offset_start field; 0 = none
};

struct Schema {
  std::uint16_t id = 0;  ///< never 0 (0 means "no schema" in a Channel)
  std::string name;      ///< e.g. "foxglove.FrameTransforms"
  std::string encoding;  ///< e.g. "jsonschema"; "" = no schema data
  std::vector<std::uint8_t> data;
  bool operator==(const Schema&) const = default;
};

struct Channel {
  std::uint16_t id = 0;
  std::uint16_t schema_id = 0;  ///< 0 = no schema
  std::string topic;
  std::string message_encoding;  ///< e.g. "json"
  StringMap metadata;
  bool operator==(const Channel&) const = default;
};

/// A message as stored; `data` is a copy (the reader hands out views instead).
struct Message {
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time = 0;      ///< ns
  std::uint64_t publish_time = 0;  ///< ns
  std::vector<std::uint8_t> data;
  bool operator==(const Message&) const = default;
};

/// Fixed part of a Chunk record (the records follow, maybe compressed).
struct ChunkHeader {
  std::uint64_t message_start_time = 0;
  std::uint64_t message_end_time = 0;
  std::uint64_t uncompressed_size = 0;
  std::uint32_t uncompressed_crc = 0;  ///< 0 = not computed
  std::string compression;             ///< "", "zstd" or "lz4"
  std::uint64_t compressed_size = 0;   ///< length of the records field as stored
};

/// One (log_time, offset into the uncompressed chunk records) pair.
struct MessageIndexEntry {
  std::uint64_t log_time = 0;
  std::uint64_t offset = 0;
  bool operator==(const MessageIndexEntry&) const = default;
};

struct MessageIndex {
  std::uint16_t channel_id = 0;
  std::vector<MessageIndexEntry> records;
};

struct ChunkIndex {
  std::uint64_t message_start_time = 0;
  std::uint64_t message_end_time = 0;
  std::uint64_t chunk_start_offset = 0;  ///< file offset of the Chunk record's opcode
  std::uint64_t chunk_length = 0;        ///< whole record incl. opcode and length
  std::map<std::uint16_t, std::uint64_t> message_index_offsets;  ///< channel -> file offset
  std::uint64_t message_index_length = 0;  ///< bytes of Message Index records after the chunk
  std::string compression;
  std::uint64_t compressed_size = 0;
  std::uint64_t uncompressed_size = 0;
  bool operator==(const ChunkIndex&) const = default;
};

struct Attachment {
  std::uint64_t log_time = 0;
  std::uint64_t create_time = 0;  ///< 0 = unknown
  std::string name;
  std::string media_type;  ///< e.g. "application/toml"
  std::vector<std::uint8_t> data;
  bool operator==(const Attachment&) const = default;
};

struct AttachmentIndex {
  std::uint64_t offset = 0;
  std::uint64_t length = 0;
  std::uint64_t log_time = 0;
  std::uint64_t create_time = 0;
  std::uint64_t data_size = 0;
  std::string name;
  std::string media_type;
  bool operator==(const AttachmentIndex&) const = default;
};

struct Statistics {
  std::uint64_t message_count = 0;
  std::uint16_t schema_count = 0;
  std::uint32_t channel_count = 0;
  std::uint32_t attachment_count = 0;
  std::uint32_t metadata_count = 0;
  std::uint32_t chunk_count = 0;
  std::uint64_t message_start_time = 0;
  std::uint64_t message_end_time = 0;
  std::map<std::uint16_t, std::uint64_t> channel_message_counts;
  bool operator==(const Statistics&) const = default;
};

struct Metadata {
  std::string name;
  StringMap metadata;
  bool operator==(const Metadata&) const = default;
};

struct MetadataIndex {
  std::uint64_t offset = 0;
  std::uint64_t length = 0;
  std::string name;
  bool operator==(const MetadataIndex&) const = default;
};

struct SummaryOffset {
  std::uint8_t group_opcode = 0;
  std::uint64_t group_start = 0;
  std::uint64_t group_length = 0;
  bool operator==(const SummaryOffset&) const = default;
};

/// CRC-32 (ISO-HDLC: reflected poly 0xEDB88320, init and final xor
/// 0xFFFFFFFF), the checksum MCAP uses everywhere. `crc` continues a
/// running value (start with 0).
std::uint32_t crc32(std::uint32_t crc, const std::uint8_t* data, std::size_t size);

}  // namespace demtrack::mcap
