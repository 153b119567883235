// The reader against damaged files: CRC mismatches reported with the
// offset of the record at fault, truncation at every byte offset, lying
// lengths, and resynchronisation after a damaged chunk.
#include <gtest/gtest.h>

#include <cstring>

#include "sim/mcap/mcap_reader.hpp"
#include "sim/mcap/mcap_records.hpp"
#include "tests/sim/mcap_test_util.hpp"

namespace demtrack::mcap {
namespace {

using testing::write_sample;

bool has_error(const Reader& r, ReadErrorKind kind, std::uint64_t offset) {
  for (const auto& e : r.errors())
    if (e.kind == kind && e.offset == offset) return true;
  return false;
}

TEST(McapIntegrity, ChunkCrcMismatchNamesTheChunkAndKeepsTheOthers) {
  auto w = write_sample(Compression::none);
  const Reader clean = Reader::open(w.bytes);
  ASSERT_TRUE(clean.ok());
  const ChunkInfo victim = clean.chunks()[2];
  // A byte in the middle of the (uncompressed) records: only the CRC can tell.
  w.bytes[victim.offset + victim.length / 2] ^= 0x01;
  const Reader r = Reader::open(w.bytes);
  EXPECT_FALSE(r.ok());
  EXPECT_TRUE(has_error(r, ReadErrorKind::bad_crc, victim.offset)) << r.first_error();
  EXPECT_NE(r.first_error().find("chunk CRC"), std::string::npos) << r.first_error();
  EXPECT_EQ(r.read_all().size(), w.messages.size() - victim.message_count);
  EXPECT_FALSE(r.chunks()[2].valid);
  // The data section CRC sees it too.
  EXPECT_EQ(r.error_count(ReadErrorKind::bad_crc), 2U);
}

TEST(McapIntegrity, CompressedChunkDamageIsDetected) {
  for (const auto c : {Compression::zstd, Compression::lz4}) {
    auto w = write_sample(c);
    const Reader clean = Reader::open(w.bytes);
    const ChunkInfo victim = clean.chunks()[1];
    w.bytes[victim.offset + victim.length - 5] ^= 0x55;
    const Reader r = Reader::open(w.bytes);
    EXPECT_TRUE(has_error(r, ReadErrorKind::bad_crc, victim.offset) ||
                has_error(r, ReadErrorKind::bad_chunk, victim.offset))
        << to_string(c) << ": " << r.first_error();
    EXPECT_EQ(r.read_all().size(), w.messages.size() - victim.message_count) << to_string(c);
  }
}

TEST(McapIntegrity, AttachmentCrcMismatchIsReportedAtItsOffset) {
  auto w = write_sample(Compression::zstd);
  const Reader clean = Reader::open(w.bytes);
  ASSERT_EQ(clean.attachments().size(), 1U);
  const auto at = clean.attachments()[0].offset;
  w.bytes[at + 9 + 8 + 8 + 4 + 20 + 4 + 16 + 8 + 10] ^= 0xFF;  // inside the data
  const Reader r = Reader::open(w.bytes);
  EXPECT_TRUE(has_error(r, ReadErrorKind::bad_crc, at)) << r.first_error();
  EXPECT_TRUE(r.attachments().empty());
  EXPECT_EQ(r.read_all().size(), w.messages.size());
}

TEST(McapIntegrity, SummaryCrcMismatchDropsTheSummaryButNotTheData) {
  auto w = write_sample(Compression::zstd);
  const Reader clean = Reader::open(w.bytes);
  const auto start = clean.summary()->summary_start;
  w.bytes[start + 12] ^= 0x10;
  const Reader r = Reader::open(w.bytes);
  EXPECT_TRUE(has_error(r, ReadErrorKind::bad_crc, start)) << r.first_error();
  EXPECT_FALSE(r.has_summary());
  EXPECT_EQ(r.read_all().size(), w.messages.size());
}

TEST(McapIntegrity, BadMagicIsNamed) {
  auto w = write_sample(Compression::none);
  w.bytes[1] = 'X';
  const Reader r = Reader::open(w.bytes);
  EXPECT_TRUE(has_error(r, ReadErrorKind::bad_magic, 0));
  EXPECT_TRUE(r.read_all().empty());
  auto w2 = write_sample(Compression::none);
  w2.bytes.back() = 0;
  const Reader r2 = Reader::open(w2.bytes);
  EXPECT_TRUE(has_error(r2, ReadErrorKind::bad_magic, w2.bytes.size() - 8));
  EXPECT_EQ(r2.read_all().size(), w2.messages.size());
}

TEST(McapIntegrity, TruncationAtEveryOffsetYieldsTheCompleteChunks) {
  const auto w = write_sample(Compression::zstd, 60, 700);
  const Reader full = Reader::open(w.bytes);
  ASSERT_TRUE(full.ok()) << full.first_error();
  ASSERT_GE(full.chunks().size(), 4U);
  const auto all = full.read_all(Order::file);
  for (std::size_t cut = 0; cut < w.bytes.size(); ++cut) {
    const std::span<const std::uint8_t> prefix(w.bytes.data(), cut);
    const Reader r = Reader::open(prefix);
    std::uint64_t expected = 0;
    for (const auto& c : full.chunks())
      if (c.offset + c.length <= cut) expected += c.message_count;
    const auto got = r.read_all(Order::file);
    ASSERT_EQ(got.size(), expected) << "cut at " << cut;
    for (std::size_t i = 0; i < got.size(); ++i) ASSERT_EQ(got[i], all[i]) << "cut at " << cut;
    ASSERT_FALSE(r.ok()) << "cut at " << cut;
    ASSERT_FALSE(r.has_summary()) << "cut at " << cut;
    if (cut >= 8) {
      ASSERT_GT(r.error_count(ReadErrorKind::truncated) + r.error_count(ReadErrorKind::bad_magic),
                0U)
          << "cut at " << cut;
    }
  }
}

TEST(McapIntegrity, TruncationErrorSaysWhereTheLastCompleteRecordEnds) {
  const auto w = write_sample(Compression::lz4);
  const Reader full = Reader::open(w.bytes);
  const auto& c = full.chunks()[3];
  const std::span<const std::uint8_t> prefix(w.bytes.data(), c.offset + 100);
  const Reader r = Reader::open(prefix);
  ASSERT_TRUE(has_error(r, ReadErrorKind::truncated, c.offset)) << r.first_error();
  EXPECT_NE(r.first_error().find("last complete record ends at " + std::to_string(c.offset)),
            std::string::npos)
      << r.first_error();
  EXPECT_EQ(r.valid_end(), c.offset);
}

TEST(McapIntegrity, LyingChunkLengthResynchronisesAtTheNextChunk) {
  auto w = write_sample(Compression::zstd);
  const Reader clean = Reader::open(w.bytes);
  const ChunkInfo victim = clean.chunks()[2];
  // Length field claims far more than the file holds.
  for (int i = 0; i < 8; ++i) w.bytes[victim.offset + 1 + static_cast<std::size_t>(i)] = 0x7F;
  const Reader r = Reader::open(w.bytes);
  EXPECT_TRUE(has_error(r, ReadErrorKind::bad_record, victim.offset)) << r.first_error();
  // Everything but the damaged chunk survives.
  EXPECT_EQ(r.read_all().size(), w.messages.size() - victim.message_count);
  EXPECT_EQ(r.chunks().size(), clean.chunks().size() - 1);
}

TEST(McapIntegrity, HugeDeclaredUncompressedSizeIsRefusedBeforeAllocating) {
  auto w = write_sample(Compression::zstd);
  const Reader clean = Reader::open(w.bytes);
  const auto at = clean.chunks()[0].offset;
  // uncompressed_size field: after opcode, length, start and end time.
  const std::uint64_t huge = 1ULL << 62;
  std::memcpy(&w.bytes[at + 9 + 16], &huge, 8);
  ReaderOptions o;
  o.max_chunk_bytes = 1 << 20;
  const Reader r = Reader::open(w.bytes, o);
  EXPECT_TRUE(has_error(r, ReadErrorKind::bad_chunk, at)) << r.first_error();
  EXPECT_NE(r.first_error().find("above the limit"), std::string::npos) << r.first_error();
  EXPECT_EQ(r.read_all().size(), w.messages.size() - clean.chunks()[0].message_count);
}

TEST(McapIntegrity, StatisticsThatLieAreReported) {
  auto w = write_sample(Compression::none);
  const Reader clean = Reader::open(w.bytes);
  // Find the statistics group and bump message_count; fix the summary CRC
  // so only the content check can notice.
  std::uint64_t stats_at = 0;
  for (const auto& g : clean.summary()->summary_offsets)
    if (g.group_opcode == static_cast<std::uint8_t>(Opcode::statistics)) stats_at = g.group_start;
  ASSERT_NE(stats_at, 0U);
  w.bytes[stats_at + 9] += 1;
  const std::uint64_t footer = w.bytes.size() - 8 - 29;
  const std::uint32_t crc =
      crc32(0, w.bytes.data() + clean.summary()->summary_start,
            static_cast<std::size_t>(footer + 25 - clean.summary()->summary_start));
  std::memcpy(&w.bytes[footer + 25], &crc, 4);
  const Reader r = Reader::open(w.bytes);
  EXPECT_TRUE(has_error(r, ReadErrorKind::bad_index, clean.summary()->summary_start))
      << r.first_error();
  EXPECT_NE(r.first_error().find("message_count 301, file has 300"), std::string::npos)
      << r.first_error();
}

TEST(McapIntegrity, WrongMessageIndexIsReported) {
  auto w = write_sample(Compression::none);
  const Reader clean = Reader::open(w.bytes);
  const auto& ci = clean.summary()->chunk_indexes[1];
  const auto mi = ci.message_index_offsets.begin()->second;
  // First entry's log time (after prefix, channel id, array length).
  w.bytes[mi + 9 + 2 + 4] ^= 0x01;
  ReaderOptions o;
  o.validate_crcs = false;  // only the index check may catch it
  const Reader r = Reader::open(w.bytes, o);
  EXPECT_TRUE(has_error(r, ReadErrorKind::bad_index, mi)) << r.first_error();
  EXPECT_EQ(r.read_all().size(), w.messages.size());
}

TEST(McapIntegrity, MessagesOnUndefinedChannelsAreCountedNotDelivered) {
  // A hand-built file: header, one message on channel 9 that was never defined.
  std::vector<std::uint8_t> f(kMagic.begin(), kMagic.end());
  records::encode(f, Header{"", "test"});
  const std::uint8_t d[2] = {1, 2};
  records::encode_message(f, 9, 0, 5, 5, d);
  const Reader r = Reader::open(f);
  EXPECT_EQ(r.error_count(ReadErrorKind::unknown_channel), 1U);
  EXPECT_TRUE(r.read_all().empty());
  EXPECT_TRUE(has_error(r, ReadErrorKind::unknown_channel, f.size() - 9 - 22 - 2));
}

TEST(McapIntegrity, ReadsFilesFromDisk) {
  const auto w = write_sample(Compression::lz4);
  const std::string path = ::testing::TempDir() + "/mcap_integrity_disk.mcap";
  {
    FileOutput* raw = nullptr;
    std::string err;
    auto f = FileOutput::open(path, err);
    ASSERT_TRUE(f) << err;
    raw = f.get();
    ASSERT_EQ(raw->write(w.bytes), 0);
  }
  const Reader r = Reader::open_file(path);
  EXPECT_TRUE(r.ok()) << r.first_error();
  EXPECT_EQ(r.read_all().size(), w.messages.size());
  const Reader missing = Reader::open_file(path + ".does-not-exist");
  EXPECT_EQ(missing.error_count(ReadErrorKind::io), 1U);
  EXPECT_NE(missing.first_error().find("cannot open"), std::string::npos);
}

}  // namespace
}  // namespace demtrack::mcap
