#include "sim/mcap/mcap_records.hpp"

#include "sim/mcap/mcap_bytes.hpp"

namespace demtrack::mcap::records {

using bytes::In;
using bytes::Out;

std::size_t begin_record(Bytes& out, Opcode op) {
  Out o(out);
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

namespace {

void u16_u64_map(Out& o, const std::map<std::uint16_t, std::uint64_t>& m) {
  const std::size_t at = o.begin_length32();
  for (const auto& [k, v] : m) {
    o.u16(k);
    o.u64(v);
  }
  o.end_length32(at);
}

bool u16_u64_map(In& in, std::map<std::uint16_t, std::uint64_t>& m) {
  In inner({});
  if (!in.block32(inner)) return false;
  m.clear();
  while (inner.remaining() > 0) {
    std::uint16_t k = 0;
    std::uint64_t v = 0;
    if (!inner.u16(k) || !inner.u64(v)) return false;
    m[k] = v;
  }
  return true;
}

}  // namespace

void encode(Bytes& out, const Header& r) {
  const auto at = begin_record(out, Opcode::header);
  Out o(out);
  o.str(r.profile);
  o.str(r.library);
  end_record(out, at);
}

void encode(Bytes& out, const Footer& r) {
  const auto at = begin_record(out, Opcode::footer);
  Out o(out);
  o.u64(r.summary_start);
  o.u64(r.summary_offset_start);
  o.u32(r.summary_crc);
  end_record(out, at);
}

void encode(Bytes& out, const Schema& r) {
  const auto at = begin_record(out, Opcode::schema);
  Out o(out);
  o.u16(r.id);
  o.str(r.name);
  o.str(r.encoding);
  o.u32(static_cast<std::uint32_t>(r.data.size()));
  o.raw(r.data);
  end_record(out, at);
}

void encode(Bytes& out, const Channel& r) {
  const auto at = begin_record(out, Opcode::channel);
  Out o(out);
  o.u16(r.id);
  o.u16(r.schema_id);
  o.str(r.topic);
  o.str(r.message_encoding);
  o.string_map(r.metadata);
  end_record(out, at);
}

void encode_message(Bytes& out, std::uint16_t channel_id, std::uint32_t sequence,
                    std::uint64_t log_time, std::uint64_t publish_time, View data) {
  const auto at = begin_record(out, Opcode::message);
  Out o(out);
  o.u16(channel_id);
  o.u32(sequence);
  o.u64(log_time);
  o.u64(publish_time);
  o.raw(data);
  end_record(out, at);
}

void encode_chunk(Bytes& out, const ChunkHeader& h, View records) {
  const auto at = begin_record(out, Opcode::chunk);
  Out o(out);
  o.u64(h.message_start_time);
  o.u64(h.message_end_time);
  o.u64(h.uncompressed_size);
  o.u32(h.uncompressed_crc);
  o.str(h.compression);
  o.u64(records.size());
  o.raw(records);
  end_record(out, at);
}

void encode(Bytes& out, const MessageIndex& r) {
  const auto at = begin_record(out, Opcode::message_index);
  Out o(out);
  o.u16(r.channel_id);
  const auto arr = o.begin_length32();
  for (const auto& e : r.records) {
    o.u64(e.log_time);
    o.u64(e.offset);
  }
  o.end_length32(arr);
  end_record(out, at);
}

void encode(Bytes& out, const ChunkIndex& r) {
  const auto at = begin_record(out, Opcode::chunk_index);
  Out o(out);
  o.u64(r.message_start_time);
  o.u64(r.message_end_time);
  o.u64(r.chunk_start_offset);
  o.u64(r.chunk_length);
  u16_u64_map(o, r.message_index_offsets);
  o.u64(r.message_index_length);
  o.str(r.compression);
  o.u64(r.compressed_size);
  o.u64(r.uncompressed_size);
  end_record(out, at);
}

void encode(Bytes& out, const Attachment& r) {
  const auto at = begin_record(out, Opcode::attachment);
  const std::size_t content_start = out.size();
  Out o(out);
  o.u64(r.log_time);
  o.u64(r.create_time);
  o.str(r.name);
  o.str(r.media_type);
  o.u64(r.data.size());
  o.raw(r.data);
  o.u32(crc32(0, out.data() + content_start, out.size() - content_start));
  end_record(out, at);
}

void encode(Bytes& out, const AttachmentIndex& r) {
  const auto at = begin_record(out, Opcode::attachment_index);
  Out o(out);
  o.u64(r.offset);
  o.u64(r.length);
  o.u64(r.log_time);
  o.u64(r.create_time);
  o.u64(r.data_size);
  o.str(r.name);
  o.str(r.media_type);
  end_record(out, at);
}

void encode(Bytes& out, const Statistics& r) {
  const auto at = begin_record(out, Opcode::statistics);
  Out o(out);
  o.u64(r.message_count);
  o.u16(r.schema_count);
  o.u32(r.channel_count);
  o.u32(r.attachment_count);
  o.u32(r.metadata_count);
  o.u32(r.chunk_count);
  o.u64(r.message_start_time);
  o.u64(r.message_end_time);
  u16_u64_map(o, r.channel_message_counts);
  end_record(out, at);
}

void encode(Bytes& out, const Metadata& r) {
  const auto at = begin_record(out, Opcode::metadata);
  Out o(out);
  o.str(r.name);
  o.string_map(r.metadata);
  end_record(out, at);
}

void encode(Bytes& out, const MetadataIndex& r) {
  const auto at = begin_record(out, Opcode::metadata_index);
  Out o(out);
  o.u64(r.offset);
  o.u64(r.length);
  o.str(r.name);
  end_record(out, at);
}

void encode(Bytes& out, const SummaryOffset& r) {
  const auto at = begin_record(out, Opcode::summary_offset);
  Out o(out);
  o.u8(r.group_opcode);
  o.u64(r.group_start);
  o.u64(r.group_length);
  end_record(out, at);
}

void encode_data_end(Bytes& out, std::uint32_t data_section_crc) {
  const auto at = begin_record(out, Opcode::data_end);
  Out o(out);
  o.u32(data_section_crc);
  end_record(out, at);
}

bool decode(View content, Header& r) {
  In in(content);
  return in.str(r.profile) && in.str(r.library);
}

bool decode(View content, Footer& r) {
  In in(content);
  return in.u64(r.summary_start) && in.u64(r.summary_offset_start) && in.u32(r.summary_crc);
}

bool decode(View content, Schema& r) {
  In in(content);
  return in.u16(r.id) && in.str(r.name) && in.str(r.encoding) && in.bytes32(r.data);
}

bool decode(View content, Channel& r) {
  In in(content);
  return in.u16(r.id) && in.u16(r.schema_id) && in.str(r.topic) && in.str(r.message_encoding) &&
         in.string_map(r.metadata);
}

bool decode(View content, MessageView& r) {
  In in(content);
  if (!(in.u16(r.channel_id) && in.u32(r.sequence) && in.u64(r.log_time) && in.u64(r.publish_time)))
    return false;
  return in.view(in.remaining(), r.data);
}

bool decode(View content, ChunkHeader& h, View& records) {
  In in(content);
  return in.u64(h.message_start_time) && in.u64(h.message_end_time) &&
         in.u64(h.uncompressed_size) && in.u32(h.uncompressed_crc) && in.str(h.compression) &&
         in.u64(h.compressed_size) && in.view(h.compressed_size, records);
}

bool decode(View content, MessageIndex& r) {
  In in(content);
  In arr({});
  if (!in.u16(r.channel_id) || !in.block32(arr)) return false;
  if (arr.remaining() % 16 != 0) return false;
  r.records.clear();
  r.records.reserve(arr.remaining() / 16);
  while (arr.remaining() > 0) {
    MessageIndexEntry e;
    if (!arr.u64(e.log_time) || !arr.u64(e.offset)) return false;
    r.records.push_back(e);
  }
  return true;
}

bool decode(View content, ChunkIndex& r) {
  In in(content);
  return in.u64(r.message_start_time) && in.u64(r.message_end_time) &&
         in.u64(r.chunk_start_offset) && in.u64(r.chunk_length) &&
         u16_u64_map(in, r.message_index_offsets) && in.u64(r.message_index_length) &&
         in.str(r.compression) && in.u64(r.compressed_size) && in.u64(r.uncompressed_size);
}

bool decode(View content, Attachment& r, std::uint32_t& stored_crc, std::uint32_t& computed_crc) {
  In in(content);
  std::uint64_t n = 0;
  View data;
  if (!(in.u64(r.log_time) && in.u64(r.create_time) && in.str(r.name) && in.str(r.media_type) &&
        in.u64(n) && in.view(n, data)))
    return false;
  computed_crc = crc32(0, content.data(), in.pos());
  if (!in.u32(stored_crc)) return false;
  r.data.assign(data.begin(), data.end());
  return true;
}

bool decode(View content, AttachmentIndex& r) {
  In in(content);
  return in.u64(r.offset) && in.u64(r.length) && in.u64(r.log_time) && in.u64(r.create_time) &&
         in.u64(r.data_size) && in.str(r.name) && in.str(r.media_type);
}

bool decode(View content, Statistics& r) {
  In in(content);
  return in.u64(r.message_count) && in.u16(r.schema_count) && in.u32(r.channel_count) &&
         in.u32(r.attachment_count) && in.u32(r.metadata_count) && in.u32(r.chunk_count) &&
         in.u64(r.message_start_time) && in.u64(r.message_end_time) &&
         u16_u64_map(in, r.channel_message_counts);
}

bool decode(View content, Metadata& r) {
  In in(content);
  return in.str(r.name) && in.string_map(r.metadata);
}

bool decode(View content, MetadataIndex& r) {
  In in(content);
  return in.u64(r.offset) && in.u64(r.length) && in.str(r.name);
}

bool decode(View content, SummaryOffset& r) {
  In in(content);
  return in.u8(r.group_opcode) && in.u64(r.group_start) && in.u64(r.group_length);
}

bool decode_data_end(View content, std::uint32_t& data_section_crc) {
  In in(content);
  return in.u32(data_section_crc);
}

}  // namespace demtrack::mcap::records
