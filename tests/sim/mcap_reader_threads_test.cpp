// The reader's chunk decompression on helper threads
// (ReaderOptions::threads, sim/mcap/mcap_chunk_prefetch.hpp) must not change
// anything it reports: the same errors (kind, offset, message), chunks,
// statistics and messages as the scan alone, for intact and for damaged
// files, and whether or not the chunks fit the retention budget.
#include <gtest/gtest.h>

#include <cstring>
#include <functional>
#include <string>
#include <vector>

#include "sim/mcap/mcap_reader.hpp"
#include "tests/sim/mcap_test_util.hpp"

namespace demtrack::mcap {
namespace {

using testing::write_sample;

// Everything a reader reports, as one comparable text.
std::string describe(const Reader& r) {
  std::string s = "errors " + std::to_string(r.error_count()) + "\n";
  for (const auto& e : r.errors())
    s += std::string(to_string(e.kind)) + "@" + std::to_string(e.offset) + ": " + e.message + "\n";
  for (const auto& c : r.chunks())
    s += "chunk @" + std::to_string(c.offset) + (c.valid ? " valid " : " invalid ") +
         std::to_string(c.message_count) + "\n";
  const auto& st = r.scanned_statistics();
  s += "stats " + std::to_string(st.message_count) + " " + std::to_string(st.chunk_count) + " " +
       std::to_string(st.message_start_time) + ".." + std::to_string(st.message_end_time) + "\n";
  s += std::string("summary ") + (r.has_summary() ? "yes" : "no") + ", valid end " +
       std::to_string(r.valid_end()) + "\n";
  for (const auto& m : r.read_all(Order::log_time)) {
    s += std::to_string(m.channel_id) + "/" + std::to_string(m.sequence) + "@" +
         std::to_string(m.log_time) + ":";
    for (const auto b : m.data) s += std::to_string(b) + ",";
    s += "\n";
  }
  return s;
}

void expect_same_for_all_thread_counts(const std::vector<std::uint8_t>& bytes,
                                       const std::string& what, ReaderOptions o = {}) {
  o.threads = 1;
  const std::string serial = describe(Reader::open(bytes, o));
  for (const unsigned threads : {2U, 4U}) {
    o.threads = threads;
    EXPECT_EQ(describe(Reader::open(bytes, o)), serial) << what << ", " << threads << " threads";
  }
}

std::vector<Compression> compressions() {
  return {Compression::none, Compression::zstd, Compression::lz4};
}

TEST(McapReaderThreads, IntactFilesReadAlike) {
  for (const auto c : compressions()) {
    const auto w = write_sample(c);
    const Reader r = Reader::open(w.bytes);
    ASSERT_TRUE(r.ok()) << r.first_error();
    ASSERT_GT(r.chunks().size(), 4U);  // enough chunks for the helpers to take some
    EXPECT_EQ(r.read_all().size(), w.messages.size());
    expect_same_for_all_thread_counts(w.bytes, "intact " + std::string(to_string(c)));
  }
}

TEST(McapReaderThreads, DamagedChunksReadAlike) {
  for (const auto c : compressions()) {
    const auto w = write_sample(c);
    const Reader clean = Reader::open(w.bytes);
    ASSERT_TRUE(clean.ok());
    for (std::size_t k = 0; k < clean.chunks().size(); k += 2) {
      const ChunkInfo& victim = clean.chunks()[k];
      // A byte inside the stored records (compressed stream or CRC-only damage).
      auto bytes = w.bytes;
      bytes[victim.offset + victim.length - 5] ^= 0x55;
      const Reader damaged = Reader::open(bytes);
      EXPECT_FALSE(damaged.ok()) << "chunk " << k;
      expect_same_for_all_thread_counts(
          bytes, std::string(to_string(c)) + ", chunk " + std::to_string(k) + " damaged");
    }
  }
}

TEST(McapReaderThreads, WrongChunkCrcAndDataCrcReadAlike) {
  auto w = write_sample(Compression::zstd);
  const Reader clean = Reader::open(w.bytes);
  // uncompressed_crc: after opcode, length, start and end time, uncompressed size.
  w.bytes[clean.chunks()[1].offset + 9 + 24] ^= 0x01;
  const Reader r = Reader::open(w.bytes);
  EXPECT_EQ(r.error_count(ReadErrorKind::bad_crc), 2U) << r.first_error();  // chunk and data
  expect_same_for_all_thread_counts(w.bytes, "chunk CRC field changed");
}

TEST(McapReaderThreads, TruncatedFilesReadAlike) {
  const auto w = write_sample(Compression::lz4);
  for (std::size_t cut = 8; cut < w.bytes.size(); cut += w.bytes.size() / 13) {
    const std::vector<std::uint8_t> bytes(w.bytes.begin(),
                                          w.bytes.begin() + static_cast<std::ptrdiff_t>(cut));
    expect_same_for_all_thread_counts(bytes, "cut at " + std::to_string(cut));
  }
}

TEST(McapReaderThreads, LyingLengthAndHugeSizesReadAlike) {
  const auto w = write_sample(Compression::zstd);
  const Reader clean = Reader::open(w.bytes);
  {
    // A chunk's record length that points past the file: the pre-pass
    // stops there, the scan resynchronises and decompresses the rest itself.
    auto bytes = w.bytes;
    const std::uint64_t lie = bytes.size();
    std::memcpy(&bytes[clean.chunks()[2].offset + 1], &lie, 8);
    const Reader r = Reader::open(bytes);
    EXPECT_GT(r.read_all().size(), 0U);
    expect_same_for_all_thread_counts(bytes, "lying chunk length");
  }
  {
    auto bytes = w.bytes;
    const std::uint64_t huge = 1ULL << 62;
    std::memcpy(&bytes[clean.chunks()[0].offset + 9 + 16], &huge, 8);
    ReaderOptions o;
    o.max_chunk_bytes = 1 << 20;
    expect_same_for_all_thread_counts(bytes, "huge declared size", o);
  }
}

TEST(McapReaderThreads, RetentionBudgetDoesNotChangeTheResult) {
  const auto w = write_sample(Compression::zstd);
  for (const std::uint64_t budget :
       {std::uint64_t{0}, std::uint64_t{5000}, std::uint64_t{1} << 30}) {
    ReaderOptions o;
    o.retain_chunk_bytes = budget;
    expect_same_for_all_thread_counts(w.bytes, "budget " + std::to_string(budget), o);
    o.threads = 2;
    EXPECT_EQ(Reader::open(w.bytes, o).read_all().size(), w.messages.size());
  }
}

TEST(McapReaderThreads, WithoutCrcChecksReadsAlike) {
  auto w = write_sample(Compression::lz4);
  const Reader clean = Reader::open(w.bytes);
  w.bytes[clean.chunks()[1].offset + 9 + 24] ^= 0x01;  // a wrong chunk CRC nobody checks
  ReaderOptions o;
  o.validate_crcs = false;
  o.threads = 2;
  const Reader r = Reader::open(w.bytes, o);
  EXPECT_EQ(r.error_count(ReadErrorKind::bad_crc), 0U) << r.first_error();
  EXPECT_EQ(r.read_all().size(), w.messages.size());
  expect_same_for_all_thread_counts(w.bytes, "CRCs not checked", o);
}

}  // namespace
}  // namespace demtrack::mcap
