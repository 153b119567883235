// Chunks read ahead on a helper thread (sim/mcap/mcap_chunk_read_ahead.hpp)
// must give what the stream's own thread gives: the same records for every
// chunk, the same errors for damaged ones, the same messages in the same
// order from a MessageStream, whether the helper or the caller did a chunk;
// and a stream dropped half-way stops its helper.
#include "sim/mcap/mcap_chunk_read_ahead.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <thread>
#include <vector>

#include "sim/mcap/mcap_message_stream.hpp"
#include "sim/mcap/mcap_reader.hpp"
#include "tests/sim/mcap_test_util.hpp"

namespace demtrack::mcap {
namespace {

using testing::streaming;
using testing::write_sample;

// Every message a stream gives, and the reader's errors after it, as text.
std::string stream_text(const std::vector<std::uint8_t>& bytes, unsigned threads, Order order) {
  const Reader r = Reader::open(bytes, streaming(threads));
  MessageStream s(r, order);
  std::string out;
  while (const MessageRef* m = s.next()) {
    out += std::to_string(m->channel_id) + "/" + std::to_string(m->sequence) + "@" +
           std::to_string(m->log_time) + " chunk " + std::to_string(m->chunk) + ":";
    for (const auto b : m->data) out += std::to_string(b) + ",";
    out += "\n";
  }
  for (const auto& e : r.errors())
    out +=
        std::string(to_string(e.kind)) + "@" + std::to_string(e.offset) + ": " + e.message + "\n";
  return out;
}

std::vector<std::size_t> all_chunks(const Reader& r) {
  std::vector<std::size_t> order;
  for (std::size_t i = 0; i < r.chunks().size(); ++i) order.push_back(i);
  return order;
}

TEST(ChunkReadAhead, EveryChunkAsLoadChunkGivesIt) {
  for (const auto c : {Compression::none, Compression::zstd, Compression::lz4}) {
    const auto w = write_sample(c);
    const Reader r = Reader::open(w.bytes, streaming(1));
    ASSERT_TRUE(r.opened_from_summary());
    ASSERT_GT(r.chunks().size(), 4U);
    // Not file order: the ring must follow the order it was given.
    std::vector<std::size_t> order = all_chunks(r);
    std::reverse(order.begin(), order.end());
    for (const std::size_t depth : {std::size_t{1}, std::size_t{3}, std::size_t{64}}) {
      ChunkReadAhead ahead(r, order, depth, true);
      std::vector<std::uint8_t> got;
      for (const std::size_t i : order) {
        std::string error;
        ASSERT_TRUE(ahead.take(got, error)) << error;
        std::vector<std::uint8_t> want;
        ASSERT_TRUE(r.load_chunk(i, want, error)) << error;
        EXPECT_EQ(got, want) << to_string(c) << ", depth " << depth << ", chunk " << i;
      }
      std::string error;
      EXPECT_FALSE(ahead.take(got, error));
      EXPECT_EQ(error, "no chunk left to read ahead");
    }
  }
}

TEST(ChunkReadAhead, TheHelperFillsTheRingAndStopsThere) {
  const auto w = write_sample(Compression::zstd);
  const Reader r = Reader::open(w.bytes, streaming(1));
  ASSERT_GT(r.chunks().size(), 4U);
  ChunkReadAhead ahead(r, all_chunks(r), 2, true);
  // Nothing taken: the helper does the first two chunks, then waits.
  while (ahead.done_by_helper() < 2) std::this_thread::yield();
  std::vector<std::uint8_t> got;
  std::string error;
  for (std::size_t k = 0; k < r.chunks().size(); ++k) ASSERT_TRUE(ahead.take(got, error)) << error;
  EXPECT_GE(ahead.done_by_helper(), 2U);
  EXPECT_LE(ahead.done_by_helper(), r.chunks().size());
}

TEST(ChunkReadAhead, ADamagedChunkGivesLoadChunksError) {
  const auto w = write_sample(Compression::zstd);
  const Reader clean = Reader::open(w.bytes);
  auto bytes = w.bytes;
  const ChunkInfo& victim = clean.chunks()[2];
  bytes[victim.offset + victim.length - 5] ^= 0x55;  // inside its compressed records
  const Reader r = Reader::open(bytes, streaming(1));
  ASSERT_TRUE(r.opened_from_summary());
  ChunkReadAhead ahead(r, all_chunks(r), 4, true);
  std::vector<std::uint8_t> got;
  for (std::size_t i = 0; i < r.chunks().size(); ++i) {
    std::string error;
    std::vector<std::uint8_t> want;
    std::string want_error;
    const bool want_ok = r.load_chunk(i, want, want_error);
    EXPECT_EQ(ahead.take(got, error), want_ok) << "chunk " << i;
    EXPECT_EQ(error, want_error) << "chunk " << i;
    EXPECT_EQ(want_ok, i != 2) << want_error;
  }
}

TEST(ChunkReadAhead, AStreamGivesTheSameWithAndWithoutTheHelper) {
  const auto w = write_sample(Compression::zstd, 3000, 1024);
  const Reader r = Reader::open(w.bytes, streaming(2));
  ASSERT_GT(r.chunks().size(), 50U);
  for (const Order order : {Order::log_time, Order::file}) {
    const std::string alone = stream_text(w.bytes, 1, order);
    EXPECT_EQ(stream_text(w.bytes, 2, order), alone);
    EXPECT_EQ(stream_text(w.bytes, 8, order), alone);
  }
  // Damaged chunks are reported (once, as before) and skipped alike.
  const Reader clean = Reader::open(w.bytes);
  auto bytes = w.bytes;
  for (const std::size_t k : {std::size_t{3}, std::size_t{20}}) {
    const ChunkInfo& victim = clean.chunks()[k];
    bytes[victim.offset + victim.length - 5] ^= 0x55;
  }
  const std::string alone = stream_text(bytes, 1, Order::log_time);
  EXPECT_NE(alone.find("@" + std::to_string(clean.chunks()[20].offset) + ": chunk"),
            std::string::npos)
      << alone.substr(alone.size() - 300);
  EXPECT_EQ(stream_text(bytes, 2, Order::log_time), alone);
}

TEST(ChunkReadAhead, AStreamDroppedHalfWayStopsItsHelper) {
  const auto w = write_sample(Compression::lz4, 3000, 1024);
  const Reader r = Reader::open(w.bytes, streaming(2));
  for (int pass = 0; pass < 20; ++pass) {
    MessageStream s(r, Order::log_time);
    for (int k = 0; k < pass * 50 && s.next() != nullptr; ++k) {
    }
  }  // each destructor joins its helper, waiting or working
  EXPECT_TRUE(r.ok()) << r.first_error();
  EXPECT_EQ(r.read_all(Order::log_time).size(), w.messages.size());
}

}  // namespace
}  // namespace demtrack::mcap
