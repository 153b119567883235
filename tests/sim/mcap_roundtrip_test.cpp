// Write -> read round trips: every message bit-identical, per compression,
// in file and log-time order; summary, indexes and statistics consistent.
#include <gtest/gtest.h>

#include <algorithm>

#include "sim/mcap/mcap_reader.hpp"
#include "sim/mcap/mcap_writer.hpp"
#include "tests/sim/mcap_test_util.hpp"

namespace demtrack::mcap {
namespace {

using testing::write_sample;

class RoundTrip : public ::testing::TestWithParam<Compression> {};

TEST_P(RoundTrip, EveryMessageBitIdenticalInFileOrder) {
  const auto w = write_sample(GetParam());
  const Reader r = Reader::open(w.bytes);
  ASSERT_TRUE(r.ok()) << r.first_error();
  EXPECT_TRUE(r.has_summary());
  const auto got = r.read_all(Order::file);
  ASSERT_EQ(got.size(), w.messages.size());
  for (std::size_t i = 0; i < got.size(); ++i) EXPECT_EQ(got[i], w.messages[i]) << "message " << i;
}

TEST_P(RoundTrip, LogTimeOrderIsSortedAndStable) {
  const auto w = write_sample(GetParam());
  const Reader r = Reader::open(w.bytes);
  ASSERT_TRUE(r.ok()) << r.first_error();
  auto expected = w.messages;
  std::stable_sort(expected.begin(), expected.end(),
                   [](const Message& a, const Message& b) { return a.log_time < b.log_time; });
  const auto got = r.read_all(Order::log_time);
  ASSERT_EQ(got.size(), expected.size());
  for (std::size_t i = 0; i < got.size(); ++i) EXPECT_EQ(got[i], expected[i]) << "message " << i;
  // The sample really interleaves: file order is not log-time order.
  EXPECT_FALSE(
      std::is_sorted(w.messages.begin(), w.messages.end(),
                     [](const Message& a, const Message& b) { return a.log_time < b.log_time; }));
}

TEST_P(RoundTrip, ChunksUseTheRequestedCompression) {
  const auto w = write_sample(GetParam());
  const Reader r = Reader::open(w.bytes);
  ASSERT_GT(r.chunks().size(), 3U);
  for (const auto& c : r.chunks()) {
    EXPECT_EQ(c.header.compression, to_string(GetParam()));
    EXPECT_TRUE(c.valid);
    if (GetParam() == Compression::none) {
      EXPECT_EQ(c.header.compressed_size, c.header.uncompressed_size);
    }
  }
}

TEST_P(RoundTrip, SummaryMatchesWhatWasWritten) {
  const auto w = write_sample(GetParam());
  const Reader r = Reader::open(w.bytes);
  ASSERT_TRUE(r.ok()) << r.first_error();
  const Summary& s = *r.summary();
  EXPECT_EQ(s.chunk_indexes, w.chunks);
  ASSERT_TRUE(s.statistics.has_value());
  EXPECT_EQ(*s.statistics, w.stats);
  EXPECT_EQ(s.statistics->message_count, 300U);
  EXPECT_EQ(s.statistics->channel_count, 3U);
  EXPECT_EQ(s.statistics->schema_count, 1U);
  EXPECT_EQ(s.statistics->attachment_count, 1U);
  EXPECT_EQ(s.statistics->metadata_count, 1U);
  EXPECT_EQ(s.statistics->chunk_count, r.chunks().size());
  EXPECT_EQ(s.statistics->channel_message_counts.at(1), 100U);
  EXPECT_EQ(s.statistics->channel_message_counts.at(3), 100U);
  EXPECT_EQ(s.schemas.size(), 1U);
  ASSERT_EQ(s.channels.size(), 3U);
  EXPECT_EQ(s.channels[0].metadata.at("k"), "v");
  EXPECT_EQ(s.channels[2].schema_id, 0);
  ASSERT_EQ(s.attachment_indexes.size(), 1U);
  EXPECT_EQ(s.attachment_indexes[0].name, "config/demtrack.toml");
  EXPECT_EQ(s.attachment_indexes[0].data_size, 300U);
  ASSERT_EQ(s.metadata_indexes.size(), 1U);
  EXPECT_EQ(s.metadata_indexes[0].name, "demtrack.recording");
  // One summary offset per non-empty group, each pointing at its opcode.
  ASSERT_EQ(s.summary_offsets.size(), 6U);
  for (const auto& g : s.summary_offsets) EXPECT_EQ(w.bytes[g.group_start], g.group_opcode);
  ASSERT_EQ(r.attachments().size(), 1U);
  EXPECT_EQ(r.attachments()[0].attachment.data, testing::payload(99, 300));
  EXPECT_EQ(r.metadata()[0].metadata.metadata.at("host"), "test");
}

TEST_P(RoundTrip, MessageIndexesPointAtTheirMessages) {
  const auto w = write_sample(GetParam());
  const Reader r = Reader::open(w.bytes);
  ASSERT_TRUE(r.ok()) << r.first_error();
  // Each chunk's index offsets name one Message Index record per channel
  // in it, right after the chunk.
  for (const auto& ci : r.summary()->chunk_indexes) {
    EXPECT_FALSE(ci.message_index_offsets.empty());
    std::uint64_t expect_at = ci.chunk_start_offset + ci.chunk_length;
    for (const auto& [channel, at] : ci.message_index_offsets) {
      EXPECT_EQ(at, expect_at) << "channel " << channel;
      EXPECT_EQ(w.bytes[at], static_cast<std::uint8_t>(Opcode::message_index));
      std::uint64_t len = 0;
      for (int i = 0; i < 8; ++i)
        len |= static_cast<std::uint64_t>(w.bytes[at + 1 + static_cast<std::uint64_t>(i)])
               << (8 * i);
      expect_at += 9 + len;
    }
    EXPECT_EQ(ci.chunk_start_offset + ci.chunk_length + ci.message_index_length, expect_at);
  }
}

TEST_P(RoundTrip, StopsEarlyWhenTheCallbackSaysSo) {
  const auto w = write_sample(GetParam());
  const Reader r = Reader::open(w.bytes);
  int seen = 0;
  const auto delivered =
      r.for_each_message(Order::log_time, [&](const MessageRef&) { return ++seen < 5; });
  EXPECT_EQ(delivered, 5U);
}

INSTANTIATE_TEST_SUITE_P(Compressions, RoundTrip,
                         ::testing::Values(Compression::none, Compression::zstd, Compression::lz4),
                         [](const ::testing::TestParamInfo<Compression>& p) {
                           return p.param == Compression::none ? std::string("none")
                                                               : std::string(to_string(p.param));
                         });

TEST(McapWriter, EmptyFileIsValid) {
  auto out = std::make_unique<MemoryOutput>();
  auto* mem = out.get();
  Writer w(std::move(out), {});
  EXPECT_TRUE(w.close());
  const Reader r = Reader::open(mem->bytes());
  EXPECT_TRUE(r.ok()) << r.first_error();
  EXPECT_TRUE(r.has_summary());
  EXPECT_EQ(r.read_all().size(), 0U);
  EXPECT_EQ(r.summary()->statistics->message_count, 0U);
}

TEST(McapWriter, SameInputGivesByteIdenticalFiles) {
  for (const auto c : {Compression::none, Compression::zstd, Compression::lz4}) {
    const auto a = write_sample(c);
    const auto b = write_sample(c);
    EXPECT_EQ(a.bytes, b.bytes) << to_string(c);
  }
  EXPECT_NE(write_sample(Compression::zstd).bytes, write_sample(Compression::lz4).bytes);
}

TEST(McapWriter, RejectsUnknownChannelAndGoesOn) {
  auto out = std::make_unique<MemoryOutput>();
  auto* mem = out.get();
  Writer w(std::move(out), {});
  const std::uint8_t d[3] = {1, 2, 3};
  EXPECT_FALSE(w.write_message(7, 0, 1, 1, d, 0));
  EXPECT_EQ(w.rejected(), 1U);
  EXPECT_TRUE(w.ok());
  EXPECT_NE(w.error().message.find("unknown channel id 7"), std::string::npos);
  EXPECT_EQ(w.add_channel(3, "/x", "json"), 0);  // schema 3 does not exist
  const auto ch = w.add_channel(0, "/x", "json");
  EXPECT_TRUE(w.write_message(ch, 0, 1, 1, d, 0));
  EXPECT_TRUE(w.close());
  EXPECT_EQ(Reader::open(mem->bytes()).read_all().size(), 1U);
}

}  // namespace
}  // namespace demtrack::mcap
