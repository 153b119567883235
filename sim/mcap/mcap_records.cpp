#include "sim/mcap/mcap_records.hpp"

namespace demtrack::mcap::records {

std::size_t begin_record(Bytes& out, Opcode op) {
  bytes::Out o(out);
  o.u8(static_cast<std::uint8_t>(op));
  const std::size_t at = out.size();
  o.u64(0);
  return at;
}

void end_record(Bytes& out, std::size_t length_at) {
  const std::uint64_t n = out.size() - length_at - 8;
  for (int i = 0; i < 8; ++i)
    out[length_at + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(n >> (8 * i));
}

void encode(Bytes& out, const Attachment& r) {
  // Every AttachmentRecord field but the computed CRC is an Attachment
  // member: no copy of the data into a record first.
  wire::encode_as<AttachmentRecord>(out, r);
}

void encode_message(Bytes& out, std::uint16_t channel_id, std::uint32_t sequence,
                    std::uint64_t log_time, std::uint64_t publish_time, View data) {
  encode(out, MessageView{channel_id, sequence, log_time, publish_time, data});
}

void encode_chunk(Bytes& out, const ChunkHeader& h, View records) {
  encode(out, ChunkRecord{h, records});
}

void encode_data_end(Bytes& out, std::uint32_t data_section_crc) {
  encode(out, DataEnd{data_section_crc});
}

bool decode(View content, ChunkHeader& h, View& records) {
  ChunkRecord c;
  if (!decode(content, c)) return false;
  records = c.records;
  h = std::move(c);  // the header part
  h.compressed_size = records.size();
  return true;
}

bool decode(View content, Attachment& r, std::uint32_t& stored_crc, std::uint32_t& computed_crc) {
  AttachmentRecord a;
  if (!decode(content, a)) return false;
  stored_crc = a.stored_crc;
  computed_crc = a.computed_crc;
  r = std::move(a);  // the attachment part
  return true;
}

bool decode_data_end(View content, std::uint32_t& data_section_crc) {
  DataEnd d;
  if (!decode(content, d)) return false;
  data_section_crc = d.data_section_crc;
  return true;
}

}  // namespace demtrack::mcap::records
