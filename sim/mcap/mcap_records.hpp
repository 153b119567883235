// Serialisation of each MCAP record's content to and from bytes. Shared by
// the writer (encode), the reader and the recovery tool (decode).
//
// encode_*: appends a complete record (opcode, u64 length, content).
// decode_*: parses a record's *content* (after the 9-byte prefix); returns
// false when a field does not fit in the content (the caller names the
// record and offset in its error). Extra trailing bytes are accepted, as
// the spec allows records to grow new fields.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "sim/mcap/mcap_format.hpp"

namespace demtrack::mcap::records {

using Bytes = std::vector<std::uint8_t>;
using View = std::span<const std::uint8_t>;

/// Appends opcode and a u64 length placeholder; returns where the length is.
std::size_t begin_record(Bytes& out, Opcode op);
/// Fills in the length reserved by begin_record.
void end_record(Bytes& out, std::size_t length_at);

void encode(Bytes& out, const Header& r);
void encode(Bytes& out, const Footer& r);
void encode(Bytes& out, const Schema& r);
void encode(Bytes& out, const Channel& r);
/// Message with its data passed separately (no copy into a Message first).
void encode_message(Bytes& out, std::uint16_t channel_id, std::uint32_t sequence,
                    std::uint64_t log_time, std::uint64_t publish_time, View data);
/// Chunk whose (possibly compressed) records field is `records`.
void encode_chunk(Bytes& out, const ChunkHeader& h, View records);
void encode(Bytes& out, const MessageIndex& r);
void encode(Bytes& out, const ChunkIndex& r);
/// Attachment with its CRC computed over the preceding content fields.
void encode(Bytes& out, const Attachment& r);
void encode(Bytes& out, const AttachmentIndex& r);
void encode(Bytes& out, const Statistics& r);
void encode(Bytes& out, const Metadata& r);
void encode(Bytes& out, const MetadataIndex& r);
void encode(Bytes& out, const SummaryOffset& r);
void encode_data_end(Bytes& out, std::uint32_t data_section_crc);

bool decode(View content, Header& r);
bool decode(View content, Footer& r);
bool decode(View content, Schema& r);
bool decode(View content, Channel& r);
/// Message fields; `data` is a view into `content`.
struct MessageView {
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time = 0;
  std::uint64_t publish_time = 0;
  View data;
};
bool decode(View content, MessageView& r);
/// Chunk fields; `records` is a view of the stored (compressed) records.
bool decode(View content, ChunkHeader& h, View& records);
bool decode(View content, MessageIndex& r);
bool decode(View content, ChunkIndex& r);
/// Attachment; `stored_crc` is the CRC field, `computed_crc` the CRC of
/// the preceding content bytes (compare when stored_crc != 0).
bool decode(View content, Attachment& r, std::uint32_t& stored_crc, std::uint32_t& computed_crc);
bool decode(View content, AttachmentIndex& r);
bool decode(View content, Statistics& r);
bool decode(View content, Metadata& r);
bool decode(View content, MetadataIndex& r);
bool decode(View content, SummaryOffset& r);
bool decode_data_end(View content, std::uint32_t& data_section_crc);

}  // namespace demtrack::mcap::records
