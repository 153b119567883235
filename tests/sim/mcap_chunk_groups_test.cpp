// Chunk groups (Writer::add_channel's chunk_group) and the channel filter
// of MessageStream: each group's channels in chunks of their own, chunks
// of other channels never read by a filtered stream, and the order the
// same as the unfiltered stream gives.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <vector>

#include "sim/mcap/mcap_message_stream.hpp"
#include "sim/mcap/mcap_reader.hpp"
#include "sim/mcap/mcap_writer.hpp"
#include "tests/sim/mcap_test_util.hpp"

namespace demtrack::mcap {
namespace {

using testing::streaming;

struct Written : testing::WrittenFile {
  std::uint16_t raw_a = 0;    ///< group 0
  std::uint16_t raw_b = 0;    ///< group 0
  std::uint16_t derived = 0;  ///< group 1 (or 0 with one group)
};

// Three channels: two "raw" at 1 kHz (ties between them), one "derived"
// at 100 Hz whose times also tie with theirs, with small chunks so each
// group closes many, at different rates.
Written write_file(bool two_groups) {
  MemoryOutput out;
  Written w;
  WriterOptions o;
  o.chunk_size = 600;
  o.max_chunk_age_ns = 7'000'000;
  {
    Writer writer(out, o);
    w.raw_a = writer.add_channel(0, "/raw/a", "raw");
    w.derived = writer.add_channel(0, "/derived", "raw", {}, two_groups ? 1 : 0);
    w.raw_b = writer.add_channel(0, "/raw/b", "raw");
    std::uint32_t seq = 0;
    const auto put = [&](std::uint16_t ch, std::uint64_t t, std::int64_t now) {
      const std::vector<std::uint8_t> data = {static_cast<std::uint8_t>(seq),
                                              static_cast<std::uint8_t>(ch), 'x', 'y'};
      EXPECT_TRUE(writer.write_message(ch, seq, t, t, data, now));
      w.messages.push_back({ch, seq, t, t, data});
      ++seq;
    };
    for (std::uint64_t ms = 0; ms < 300; ++ms) {
      const std::uint64_t t = 1'000'000'000 + ms * 1'000'000;
      const auto now = static_cast<std::int64_t>(ms * 1'000'000);
      put(w.raw_a, t, now);
      put(w.raw_b, t, now);
      // A derived message of an earlier time, as a frame assembled later is.
      if (ms % 10 == 9) put(w.derived, t - 4'000'000, now);
    }
    w.cut = out.bytes();
    EXPECT_TRUE(writer.close());
  }
  w.finished = out.bytes();
  return w;
}

std::vector<Message> messages_of(const Reader& r, std::vector<std::uint16_t> channels) {
  MessageStream s(r, Order::log_time, channels);
  std::vector<Message> got;
  while (const MessageRef* m = s.next())
    got.push_back({m->channel_id, m->sequence, m->log_time, m->publish_time,
                   std::vector<std::uint8_t>(m->data.begin(), m->data.end())});
  return got;
}

std::vector<Message> only(const std::vector<Message>& all, std::vector<std::uint16_t> channels) {
  std::vector<Message> out;
  for (const Message& m : all)
    if (std::find(channels.begin(), channels.end(), m.channel_id) != channels.end())
      out.push_back(m);
  return out;
}

std::vector<Message> by_log_time(std::vector<Message> m) {
  std::stable_sort(m.begin(), m.end(),
                   [](const Message& a, const Message& b) { return a.log_time < b.log_time; });
  return m;
}

TEST(McapChunkGroups, EachChunkHoldsTheChannelsOfOneGroup) {
  const Written w = write_file(true);
  const Reader r = Reader::open(w.finished);
  ASSERT_TRUE(r.ok()) << r.first_error();
  ASSERT_TRUE(r.summary());
  std::size_t raw_chunks = 0;
  std::size_t derived_chunks = 0;
  for (const ChunkIndex& ci : r.summary()->chunk_indexes) {
    const bool derived = ci.message_index_offsets.count(w.derived) != 0;
    if (derived) {
      ++derived_chunks;
      EXPECT_EQ(ci.message_index_offsets.size(), 1U);
    } else {
      ++raw_chunks;
    }
  }
  EXPECT_GT(raw_chunks, 10U);
  EXPECT_GT(derived_chunks, 1U);
  // Every message is there, and each group's messages read by log time
  // are the stable sort of what was written to it.
  EXPECT_EQ(r.read_all(Order::log_time).size(), w.messages.size());
  EXPECT_EQ(only(r.read_all(Order::log_time), {w.raw_a, w.raw_b}),
            by_log_time(only(w.messages, {w.raw_a, w.raw_b})));
  EXPECT_EQ(only(r.read_all(Order::log_time), {w.derived}),
            by_log_time(only(w.messages, {w.derived})));
}

TEST(McapChunkGroups, OneGroupGivesTheFileOfASingleOpenChunk) {
  // Group 0 for every channel: the file as before groups existed, byte for byte.
  MemoryOutput grouped;
  MemoryOutput plain;
  for (MemoryOutput* out : {&grouped, &plain}) {
    Writer writer(*out, {});
    const auto a = out == &grouped ? writer.add_channel(0, "/a", "raw", {}, 0)
                                   : writer.add_channel(0, "/a", "raw");
    for (std::uint32_t i = 0; i < 50; ++i)
      EXPECT_TRUE(writer.write_message(a, i, i, i, std::vector<std::uint8_t>{1, 2}, 0));
    EXPECT_TRUE(writer.close());
  }
  EXPECT_EQ(grouped.bytes(), plain.bytes());
}

TEST(McapChunkGroups, AFilteredStreamReadsOnlyTheChunksOfItsChannels) {
  const Written w = write_file(true);
  const std::vector<std::uint16_t> raw = {w.raw_a, w.raw_b};
  for (const bool stream_reader : {true, false}) {
    const Reader r = Reader::open(w.finished, stream_reader ? streaming() : ReaderOptions{});
    std::size_t raw_chunks = 0;
    for (const ChunkInfo& c : r.chunks())
      raw_chunks += (c.channel_mask & ChunkInfo::channel_bit(w.derived)) == 0 ? 1 : 0;
    MessageStream filtered(r, Order::log_time, raw);
    MessageStream all(r, Order::log_time);
    EXPECT_EQ(filtered.chunks_to_load(), raw_chunks);
    EXPECT_LT(filtered.chunks_to_load(), all.chunks_to_load());
    // The same messages, in the same order, as the unfiltered stream's.
    EXPECT_EQ(messages_of(r, raw), only(messages_of(r, {w.raw_a, w.raw_b, w.derived}), raw));
    EXPECT_EQ(messages_of(r, raw), by_log_time(only(w.messages, raw)));
    EXPECT_EQ(messages_of(r, {w.derived}), by_log_time(only(w.messages, {w.derived})));
    EXPECT_TRUE(r.ok()) << r.first_error();
  }
}

TEST(McapChunkGroups, AFilterOnOneGroupFilesKeepsTheOrderOfTies) {
  // One group: raw and derived share chunks, so the filter drops messages
  // inside chunks instead of whole chunks; the order is still the
  // unfiltered stream's, ties in file order.
  const Written w = write_file(false);
  const Reader r = Reader::open(w.finished, streaming());
  const std::vector<std::uint16_t> raw = {w.raw_a, w.raw_b};
  const auto everything = messages_of(r, {w.raw_a, w.raw_b, w.derived});
  EXPECT_EQ(everything, by_log_time(w.messages));
  EXPECT_EQ(messages_of(r, raw), only(everything, raw));
  EXPECT_EQ(messages_of(r, {}).size(), 0U);
}

TEST(McapChunkGroups, ACutFileIsScannedAndFilteredAlike) {
  const Written w = write_file(true);
  const Reader r = Reader::open(w.cut, streaming());
  ASSERT_FALSE(r.opened_from_summary());
  const std::vector<std::uint16_t> raw = {w.raw_a, w.raw_b};
  MessageStream filtered(r, Order::log_time, raw);
  MessageStream all(r, Order::log_time);
  EXPECT_LT(filtered.chunks_to_load(), all.chunks_to_load());
  // The cut file lacks the chunks still open at the cut: compare with its own full read.
  EXPECT_EQ(messages_of(r, raw), only(r.read_all(Order::log_time), raw));
  EXPECT_FALSE(messages_of(r, raw).empty());
}

TEST(McapChunkGroups, AChunkGroupOutOfRangeIsRejected) {
  MemoryOutput out;
  Writer writer(out, {});
  EXPECT_EQ(writer.add_channel(0, "/x", "raw", {}, Writer::kMaxChunkGroups), 0);
  EXPECT_EQ(writer.rejected(), 1U);
  EXPECT_NE(writer.add_channel(0, "/x", "raw", {}, Writer::kMaxChunkGroups - 1), 0);
  EXPECT_TRUE(writer.ok());
}

}  // namespace
}  // namespace demtrack::mcap
