// The record table (mcap_records.hpp): every record decodes to what was
// encoded, takes exactly the bytes it wrote, and refuses every cut of its
// content; the bytes follow the spec's layout.
#include <gtest/gtest.h>

#include <algorithm>

#include "sim/mcap/mcap_records.hpp"

namespace demtrack::mcap::records {
namespace {

// Encodes r, checks the record prefix, and returns the content.
template <class R>
Bytes content_of(const R& r, Opcode op) {
  Bytes out;
  encode(out, r);
  EXPECT_GE(out.size(), kRecordPrefixSize);
  EXPECT_EQ(out[0], static_cast<std::uint8_t>(op));
  std::uint64_t n = 0;
  for (int i = 0; i < 8; ++i) n |= std::uint64_t{out[1 + static_cast<std::size_t>(i)]} << (8 * i);
  EXPECT_EQ(n, out.size() - kRecordPrefixSize);
  return Bytes(out.begin() + kRecordPrefixSize, out.end());
}

// Round trip, exact size, and every shorter content refused.
template <class R>
void round_trip(const R& r, Opcode op) {
  const Bytes c = content_of(r, op);
  R back;
  ASSERT_TRUE(decode_exact(c, back));
  EXPECT_EQ(back, r);
  for (std::size_t cut = 0; cut < c.size(); ++cut) {
    R part;
    EXPECT_FALSE(decode(View(c).first(cut), part)) << to_string(op) << " cut at " << cut;
  }
  Bytes longer = c;
  longer.push_back(0);  // a newer writer's extra field
  EXPECT_TRUE(decode(longer, back));
  EXPECT_FALSE(decode_exact(longer, back));
}

TEST(McapRecords, EveryRecordRoundTripsAndRefusesEveryCut) {
  round_trip(Schema{7, "demtrack.Frame", "jsonschema", {1, 2, 3}}, Opcode::schema);
  round_trip(Channel{3, 7, "/frames", "json", {{"a", "1"}, {"b", ""}}}, Opcode::channel);
  round_trip(ChunkIndex{1, 2, 3, 4, {{1, 10}, {2, 20}}, 5, "zstd", 6, 7}, Opcode::chunk_index);
  round_trip(AttachmentIndex{1, 2, 3, 4, 5, "cal.toml", "application/toml"},
             Opcode::attachment_index);
  round_trip(Statistics{1, 2, 3, 4, 5, 6, 7, 8, {{1, 9}}}, Opcode::statistics);
  round_trip(Metadata{"session", {{"seed", "1"}}}, Opcode::metadata);
  round_trip(MetadataIndex{1, 2, "session"}, Opcode::metadata_index);
  round_trip(SummaryOffset{0x04, 100, 200}, Opcode::summary_offset);
}

TEST(McapRecords, ChannelBytesFollowTheSpec) {
  // id u16, schema_id u16, topic String, message_encoding String,
  // metadata Map<String, String>; all little-endian, lengths in bytes.
  const Bytes want = {3,  0, 7, 0,                                           // ids
                      2,  0, 0, 0, '/', 't', 1, 0, 0,   0, 'j',              // strings
                      10, 0, 0, 0, 1,   0,   0, 0, 'k', 1, 0,   0, 0, 'v'};  // map
  EXPECT_EQ(content_of(Channel{3, 7, "/t", "j", {{"k", "v"}}}, Opcode::channel), want);
}

TEST(McapRecords, MessageDataIsTheRestOfTheContent) {
  const std::uint8_t payload[3] = {9, 8, 7};
  Bytes out;
  encode_message(out, 2, 5, 100, 101, payload);
  MessageView m;
  ASSERT_TRUE(decode(View(out).subspan(kRecordPrefixSize), m));
  EXPECT_EQ(m.channel_id, 2);
  EXPECT_EQ(m.sequence, 5U);
  EXPECT_EQ(m.log_time, 100U);
  EXPECT_EQ(m.publish_time, 101U);
  EXPECT_TRUE(std::equal(m.data.begin(), m.data.end(), payload, payload + 3));
  EXPECT_FALSE(decode(View(out).subspan(kRecordPrefixSize, 21), m));  // header is 22 bytes
}

TEST(McapRecords, ChunkHeaderTakesItsCompressedSizeFromTheRecords) {
  ChunkHeader h{1, 2, 3, 4, "lz4", 999};  // compressed_size is not what is written
  const std::uint8_t stored[2] = {5, 6};
  Bytes out;
  encode_chunk(out, h, stored);
  ChunkHeader back;
  View records;
  ASSERT_TRUE(decode(View(out).subspan(kRecordPrefixSize), back, records));
  EXPECT_EQ(back.compression, "lz4");
  EXPECT_EQ(back.uncompressed_crc, 4U);
  EXPECT_EQ(back.compressed_size, 2U);
  ASSERT_EQ(records.size(), 2U);
  EXPECT_EQ(records[1], 6);
}

TEST(McapRecords, AttachmentCrcCoversThePrecedingFields) {
  const Attachment a{1, 2, "cal.toml", "application/toml", {'x', '=', '1'}};
  Bytes out;
  encode(out, a);
  Bytes c(out.begin() + kRecordPrefixSize, out.end());
  Attachment back;
  std::uint32_t stored = 0;
  std::uint32_t computed = 0;
  ASSERT_TRUE(decode(c, back, stored, computed));
  EXPECT_EQ(back, a);
  EXPECT_NE(stored, 0U);
  EXPECT_EQ(stored, computed);
  c[20] ^= 1;  // a byte of the name
  ASSERT_TRUE(decode(c, back, stored, computed));
  EXPECT_NE(stored, computed);
}

TEST(McapRecords, MessageIndexRefusesAPartialEntry) {
  const MessageIndex mi{4, {{10, 0}, {11, 30}}};
  Bytes c = content_of(mi, Opcode::message_index);
  MessageIndex back;
  ASSERT_TRUE(decode_exact(c, back));
  EXPECT_EQ(back.channel_id, 4);
  EXPECT_EQ(back.records, mi.records);
  c[2] -= 1;  // the array's byte length: 31, not a whole number of entries
  EXPECT_FALSE(decode(c, back));
}

TEST(McapRecords, ARepeatedMapKeyKeepsItsLastValue) {
  // name "" and a map {"k": "1", "k": "2"}, as another writer might emit.
  const Bytes c = {0, 0, 0, 0,   20, 0, 0, 0, 1,   0, 0, 0, 'k', 1,
                   0, 0, 0, '1', 1,  0, 0, 0, 'k', 1, 0, 0, 0,   '2'};
  Metadata m;
  ASSERT_TRUE(decode_exact(c, m));
  EXPECT_EQ(m.metadata.at("k"), "2");
}

TEST(McapRecords, HeaderFooterAndDataEnd) {
  Bytes out;
  encode(out, Header{"demtrack", "lib 1"});
  Header h;
  ASSERT_TRUE(decode_exact(View(out).subspan(kRecordPrefixSize), h));
  EXPECT_EQ(h.profile, "demtrack");
  EXPECT_EQ(h.library, "lib 1");

  out.clear();
  encode(out, Footer{10, 20, 30});
  EXPECT_EQ(out.size(), kRecordPrefixSize + kFooterContentSize);
  Footer f;
  ASSERT_TRUE(decode_exact(View(out).subspan(kRecordPrefixSize), f));
  EXPECT_EQ(f.summary_offset_start, 20U);
  EXPECT_EQ(f.summary_crc, 30U);

  out.clear();
  encode_data_end(out, 0xDEADBEEF);
  std::uint32_t crc = 0;
  ASSERT_TRUE(decode_data_end(View(out).subspan(kRecordPrefixSize), crc));
  EXPECT_EQ(crc, 0xDEADBEEFU);
  EXPECT_FALSE(decode_data_end(View(out).subspan(kRecordPrefixSize, 3), crc));
}

}  // namespace
}  // namespace demtrack::mcap::records
