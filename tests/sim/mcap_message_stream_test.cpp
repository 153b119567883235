// The streaming reader (ReaderOptions::streaming): opened from the summary,
// chunks decompressed on demand and merged by log time; a file without a
// summary scanned instead; damage found while iterating reported.
#include "sim/mcap/mcap_message_stream.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "sim/mcap/mcap_reader.hpp"
#include "sim/mcap/mcap_writer.hpp"
#include "tests/sim/mcap_test_util.hpp"

namespace demtrack::mcap {
namespace {

using testing::streaming;
using Written = testing::WrittenFile;

// Chunks of the given log times (one chunk per inner list, flushed by
// hand), on two channels taken in turn: they overlap in time, one is out
// of order inside, one ties with another chunk's times.
Written write_chunks(const std::vector<std::vector<std::uint64_t>>& chunks) {
  MemoryOutput out;
  Written w;
  {
    Writer writer(out, {});
    const auto schema = writer.add_schema("s", "jsonschema", std::string_view("{}"));
    const std::uint16_t channels[2] = {writer.add_channel(schema, "/a", "json"),
                                       writer.add_channel(schema, "/b", "json")};
    std::uint32_t seq = 0;
    for (const auto& times : chunks) {
      for (const std::uint64_t t : times) {
        const std::uint16_t ch = channels[seq % 2];
        const std::vector<std::uint8_t> data = {static_cast<std::uint8_t>(seq), 'x'};
        EXPECT_TRUE(writer.write_message(ch, seq, t, t, data, 0));
        w.messages.push_back({ch, seq, t, t, data});
        ++seq;
      }
      EXPECT_TRUE(writer.flush());
    }
    w.cut = out.bytes();
    EXPECT_TRUE(writer.close());
  }
  w.finished = out.bytes();
  return w;
}

std::vector<Message> by_log_time(std::vector<Message> m) {
  std::stable_sort(m.begin(), m.end(),
                   [](const Message& a, const Message& b) { return a.log_time < b.log_time; });
  return m;
}

const std::vector<std::vector<std::uint64_t>> kOverlapping = {
    {10, 30, 50, 70}, {20, 30, 40}, {60, 5, 80}, {80, 90}, {85, 100, 110}};

TEST(MessageStream, OverlappingChunksMergeInLogTimeOrder) {
  const Written w = write_chunks(kOverlapping);
  const Reader r = Reader::open(w.finished, streaming());
  ASSERT_TRUE(r.readable()) << r.first_error();
  EXPECT_TRUE(r.opened_from_summary());
  EXPECT_EQ(r.chunks().size(), kOverlapping.size());
  EXPECT_EQ(r.scanned_statistics().message_count, w.messages.size());
  const auto got = r.read_all(Order::log_time);
  EXPECT_EQ(got, by_log_time(w.messages));
  // What the indexed reader (a per-message index, a sort) gives.
  EXPECT_EQ(got, Reader::open(w.finished).read_all(Order::log_time));
  EXPECT_EQ(r.read_all(Order::file), w.messages);
  EXPECT_TRUE(r.ok()) << r.first_error();
}

TEST(MessageStream, HoldsOnlyTheChunksOverlappingInTime) {
  std::vector<std::vector<std::uint64_t>> sequential;
  for (std::uint64_t c = 0; c < 40; ++c) sequential.push_back({c * 10, c * 10 + 5, c * 10 + 9});
  const Written w = write_chunks(sequential);
  const Reader r = Reader::open(w.finished, streaming());
  ASSERT_TRUE(r.opened_from_summary());
  MessageStream s(r, Order::log_time);
  std::size_t n = 0;
  std::size_t most = 0;
  while (s.next()) {
    ++n;
    most = std::max(most, s.chunks_held());
  }
  EXPECT_EQ(n, 120U);
  EXPECT_EQ(most, 1U);
  // Overlapping chunks are held together while they overlap, no more.
  const Written o = write_chunks(kOverlapping);
  const Reader ro = Reader::open(o.finished, streaming());
  MessageStream so(ro, Order::log_time);
  most = 0;
  while (so.next()) most = std::max(most, so.chunks_held());
  EXPECT_GE(most, 2U);
  EXPECT_LT(most, kOverlapping.size());
}

TEST(MessageStream, AFileWithoutSummaryIsScannedAndStillReads) {
  const Written w = write_chunks(kOverlapping);
  const Reader r = Reader::open(w.cut, streaming());
  ASSERT_TRUE(r.readable());
  EXPECT_FALSE(r.has_summary());
  EXPECT_FALSE(r.opened_from_summary());
  EXPECT_EQ(r.error_count(ReadErrorKind::truncated), 1U);  // a cut file, as SIGKILL leaves
  EXPECT_EQ(r.chunks().size(), kOverlapping.size());
  EXPECT_EQ(r.read_all(Order::log_time), by_log_time(w.messages));
  EXPECT_EQ(r.read_all(Order::file), w.messages);
}

TEST(MessageStream, VerifyDataScansAFinishedFileAndChecksItsIndexes) {
  const Written w = write_chunks(kOverlapping);
  ReaderOptions o = streaming();
  o.verify_data = true;
  const Reader r = Reader::open(w.finished, o);
  EXPECT_FALSE(r.opened_from_summary());
  EXPECT_TRUE(r.ok()) << r.first_error();  // chunk indexes checked against the chunks
  EXPECT_EQ(r.read_all(Order::log_time), by_log_time(w.messages));
  // A chunk index that lies about its message indexes is caught.
  std::vector<std::uint8_t> bad = w.finished;
  const Reader plain = Reader::open(w.finished);
  const std::uint64_t mi = plain.summary()->chunk_indexes[1].message_index_offsets.begin()->second;
  bad[static_cast<std::size_t>(mi) + 9] ^= 0x01;  // the channel id of that message index
  const Reader damaged = Reader::open(bad, o);
  EXPECT_GT(damaged.error_count(ReadErrorKind::bad_index), 0U);
}

TEST(MessageStream, ADamagedChunkIsReportedWhenReachedAndSkipped) {
  const Written w = write_chunks(kOverlapping);
  const Reader plain = Reader::open(w.finished);
  const ChunkInfo& c = plain.chunks()[1];
  std::vector<std::uint8_t> bad = w.finished;
  bad[static_cast<std::size_t>(c.offset + c.length - 2)] ^= 0xFF;  // inside its stored records
  const Reader r = Reader::open(bad, streaming());
  ASSERT_TRUE(r.opened_from_summary());  // the summary is intact: nothing read yet
  EXPECT_TRUE(r.ok());
  const auto got = r.read_all(Order::log_time);
  EXPECT_EQ(got.size(), w.messages.size() - kOverlapping[1].size());
  ASSERT_EQ(r.error_count(), 1U);
  EXPECT_EQ(r.errors().front().offset, c.offset);
  EXPECT_TRUE(r.errors().front().kind == ReadErrorKind::bad_chunk ||
              r.errors().front().kind == ReadErrorKind::bad_crc);
  r.read_all(Order::log_time);  // a second pass reports it no second time
  EXPECT_EQ(r.error_count(), 1U);
}

TEST(MessageStream, OneChunkInRecordOrder) {
  const Written w = write_chunks(kOverlapping);
  const Reader r = Reader::open(w.finished, streaming());
  std::vector<std::uint64_t> times;
  r.for_each_message_in_chunk(2, [&](const MessageRef& m) {
    times.push_back(m.log_time);
    EXPECT_TRUE(m.in_chunk);
    EXPECT_EQ(m.chunk, 2U);
    return true;
  });
  EXPECT_EQ(times, kOverlapping[2]);
}

}  // namespace
}  // namespace demtrack::mcap
