// Writer behaviour beyond round trips: chunk closing by size and by the
// caller's clock, sync policy, and write errors (a full disk).
#include <gtest/gtest.h>

#include <cerrno>

#include "sim/mcap/mcap_reader.hpp"
#include "sim/mcap/mcap_writer.hpp"
#include "tests/sim/mcap_test_util.hpp"

namespace demtrack::mcap {
namespace {

constexpr std::int64_t kMs = 1'000'000;

TEST(McapWriterBounds, ClosesAChunkWhenItsTimeBoundPasses) {
  MemoryOutput out;
  WriterOptions o;
  o.chunk_size = UINT64_MAX;  // only the time bound closes chunks
  o.max_chunk_age_ns = 100 * kMs;
  Writer w(out, o);
  const auto ch = w.add_channel(0, "/x", "raw");
  const std::uint8_t d[4] = {1, 2, 3, 4};
  const std::int64_t t0 = 5'000 * kMs;
  for (int i = 0; i < 100; ++i) ASSERT_TRUE(w.write_message(ch, 0, 1, 1, d, t0 + i * kMs));
  EXPECT_EQ(w.chunk_indexes().size(), 0U);  // 99 ms of data: still open
  const auto before = out.bytes().size();
  ASSERT_TRUE(w.write_message(ch, 0, 1, 1, d, t0 + 100 * kMs));
  EXPECT_EQ(w.chunk_indexes().size(), 1U);
  EXPECT_GT(out.bytes().size(), before);  // on the output, not in a buffer
  EXPECT_EQ(w.open_chunk_bytes(), 0U);
  // poll() alone closes a chunk when nothing more arrives.
  ASSERT_TRUE(w.write_message(ch, 0, 2, 2, d, t0 + 150 * kMs));
  EXPECT_TRUE(w.poll(t0 + 249 * kMs));
  EXPECT_EQ(w.chunk_indexes().size(), 1U);
  EXPECT_TRUE(w.poll(t0 + 250 * kMs));
  EXPECT_EQ(w.chunk_indexes().size(), 2U);
  // A clock that went backwards never closes early.
  ASSERT_TRUE(w.write_message(ch, 0, 3, 3, d, t0 + 300 * kMs));
  EXPECT_TRUE(w.poll(t0));
  EXPECT_EQ(w.chunk_indexes().size(), 2U);
}

TEST(McapWriterBounds, AtMostTheTimeBoundOfDataIsEverInMemory) {
  // 1 kHz messages, log time == caller time: every closed chunk spans
  // less than the 100 ms bound, and what is unflushed never exceeds it.
  MemoryOutput out;
  WriterOptions o;
  o.chunk_size = UINT64_MAX;
  Writer w(out, o);
  const auto ch = w.add_channel(0, "/x", "raw");
  const std::uint8_t d[16] = {};
  std::int64_t first_unflushed = -1;
  std::size_t chunks = 0;
  for (int i = 0; i < 1000; ++i) {
    const std::int64_t t = 1'000 * kMs + i * kMs;
    if (first_unflushed < 0) first_unflushed = t;
    ASSERT_TRUE(
        w.write_message(ch, 0, static_cast<std::uint64_t>(t), static_cast<std::uint64_t>(t), d, t));
    if (w.chunk_indexes().size() != chunks) {
      chunks = w.chunk_indexes().size();
      first_unflushed = -1;
    } else {
      ASSERT_LT(t - first_unflushed, 100 * kMs);
    }
  }
  for (const auto& c : w.chunk_indexes())
    EXPECT_LE(c.message_end_time - c.message_start_time, 100U * kMs);
  EXPECT_GE(w.chunk_indexes().size(), 9U);
}

TEST(McapWriterBounds, ClosesAChunkAtTheSizeBound) {
  MemoryOutput out;
  WriterOptions o;
  o.chunk_size = 1000;
  o.max_chunk_age_ns = INT64_MAX;
  Writer w(out, o);
  const auto ch = w.add_channel(0, "/x", "raw");
  const std::vector<std::uint8_t> d(100 - 31, 7);  // 100-byte message records
  for (int i = 0; i < 25; ++i) ASSERT_TRUE(w.write_message(ch, 0, 1, 1, d, 0));
  EXPECT_EQ(w.chunk_indexes().size(), 2U);
  for (const auto& c : w.chunk_indexes()) EXPECT_EQ(c.uncompressed_size, 1000U);
  EXPECT_EQ(w.open_chunk_bytes(), 500U);
}

TEST(McapWriterBounds, SyncPolicyEveryChunkSyncsEachChunk) {
  for (const auto policy : {SyncPolicy::none, SyncPolicy::every_chunk}) {
    MemoryOutput out;
    WriterOptions o;
    o.sync = policy;
    o.chunk_size = 200;
    Writer w(out, o);
    const auto ch = w.add_channel(0, "/x", "raw");
    const std::uint8_t d[100] = {};
    for (int i = 0; i < 10; ++i) w.write_message(ch, 0, 1, 1, d, 0);
    const int syncs_before_chunks = policy == SyncPolicy::none ? 0 : 2;  // header, channel
    EXPECT_EQ(out.syncs(),
              syncs_before_chunks +
                  (policy == SyncPolicy::none ? 0 : static_cast<int>(w.chunk_indexes().size())));
  }
}

TEST(McapWriterErrors, FullDiskIsAClearErrorAndStopsCleanly) {
  // /dev/full: every write fails with ENOSPC.
  auto w = Writer::open_file("/dev/full", {});
  EXPECT_TRUE(w->failed());
  EXPECT_EQ(w->error().sys_errno, ENOSPC);
  EXPECT_NE(w->error().message.find("No space left on device"), std::string::npos)
      << w->error().message;
  EXPECT_EQ(w->add_channel(0, "/x", "raw"), 0);
  const std::uint8_t d[1] = {0};
  EXPECT_FALSE(w->write_message(1, 0, 1, 1, d, 0));
  EXPECT_FALSE(w->close());
}

TEST(McapWriterErrors, DiskFillingMidRecordingLeavesAReadablePrefix) {
  const auto full = testing::write_sample(Compression::zstd);
  MemoryOutput out(full.bytes.size() / 2);  // the disk fills half way
  WriterOptions o;
  o.compression = Compression::zstd;
  o.chunk_size = 2048;
  o.max_chunk_age_ns = 1'000'000'000;
  Writer w(out, o);
  const auto ch = w.add_channel(0, "/x", "raw");
  std::uint64_t accepted = 0;
  bool stopped = false;
  for (int i = 0; i < 2000 && !stopped; ++i) {
    const auto p = testing::payload(static_cast<std::uint32_t>(i), 50);
    if (w.write_message(ch, static_cast<std::uint32_t>(i), static_cast<std::uint64_t>(i),
                        static_cast<std::uint64_t>(i), p, 0))
      ++accepted;
    stopped = w.failed();
  }
  ASSERT_TRUE(stopped);
  EXPECT_EQ(w.error().sys_errno, ENOSPC);
  EXPECT_NE(w.error().message.find("recording stopped"), std::string::npos);
  EXPECT_NE(w.error().message.find("file kept up to offset " + std::to_string(w.bytes_written())),
            std::string::npos)
      << w.error().message;
  EXPECT_FALSE(w.close());
  // The partial chunk was removed: the file ends exactly after the last good record.
  EXPECT_EQ(out.bytes().size(), w.bytes_written());
  const Reader r = Reader::open(out.bytes());
  EXPECT_EQ(r.error_count(), 1U) << r.first_error();  // only "no data end"
  EXPECT_EQ(r.error_count(ReadErrorKind::truncated), 1U);
  const auto got = r.read_all();
  EXPECT_GT(got.size(), 0U);
  EXPECT_LT(got.size(), accepted);  // the open chunk was lost, nothing else
  for (std::size_t i = 0; i < got.size(); ++i) ASSERT_EQ(got[i].sequence, i);
}

}  // namespace
}  // namespace demtrack::mcap
