// Recovery: a cut or damaged recording becomes a valid indexed file that
// keeps every complete chunk and message.
#include <gtest/gtest.h>

#include <cstdio>

#include <fstream>

#include "sim/mcap/mcap_reader.hpp"
#include "sim/mcap/mcap_recover.hpp"
#include "tests/sim/mcap_test_util.hpp"

namespace demtrack::mcap {
namespace {

using testing::write_sample;

TEST(McapRecover, IntactFileIsRebuiltByteIdentical) {
  for (const auto c : {Compression::none, Compression::zstd, Compression::lz4}) {
    const auto w = write_sample(c);
    MemoryOutput out;
    const auto report = recover(Reader::open(w.bytes), out);
    ASSERT_TRUE(report.ok) << report.error;
    EXPECT_FALSE(report.ids_renumbered);
    EXPECT_EQ(out.bytes(), w.bytes) << to_string(c);
  }
}

TEST(McapRecover, CutFileKeepsEveryCompleteChunk) {
  const auto w = write_sample(Compression::zstd);
  const Reader full = Reader::open(w.bytes);
  const std::size_t cut_at = w.bytes.size() * 2 / 3;
  const std::span<const std::uint8_t> cut(w.bytes.data(), cut_at);
  const Reader in = Reader::open(cut);
  ASSERT_FALSE(in.has_summary());
  MemoryOutput out;
  const auto report = recover(in, out);
  ASSERT_TRUE(report.ok) << report.error;
  EXPECT_FALSE(report.input_had_summary);
  EXPECT_FALSE(report.input_errors.empty());

  std::uint64_t complete_chunks = 0;
  std::uint64_t expected_messages = 0;
  for (const auto& c : full.chunks()) {
    if (c.offset + c.length <= cut_at) {
      ++complete_chunks;
      expected_messages += c.message_count;
    }
  }
  ASSERT_GT(expected_messages, 0U);
  EXPECT_EQ(report.messages, expected_messages);
  EXPECT_EQ(report.chunks_kept, complete_chunks);

  const Reader r = Reader::open(out.bytes());
  ASSERT_TRUE(r.ok()) << r.first_error();
  ASSERT_TRUE(r.has_summary());
  EXPECT_EQ(r.summary()->statistics->message_count, expected_messages);
  EXPECT_EQ(r.summary()->chunk_indexes.size(), complete_chunks);
  const auto got = r.read_all(Order::file);
  ASSERT_EQ(got.size(), expected_messages);
  for (std::size_t i = 0; i < got.size(); ++i) EXPECT_EQ(got[i], w.messages[i]) << i;
  EXPECT_EQ(r.channels().size(), 3U);
  EXPECT_EQ(r.metadata().size(), 1U);
}

TEST(McapRecover, DamagedChunkIsDroppedAndTheRestKept) {
  auto w = write_sample(Compression::none);
  const Reader clean = Reader::open(w.bytes);
  const auto victim = clean.chunks()[1];
  w.bytes[victim.offset + victim.length - 3] ^= 0x80;
  MemoryOutput out;
  const auto report = recover(Reader::open(w.bytes), out);
  ASSERT_TRUE(report.ok) << report.error;
  EXPECT_EQ(report.chunks_dropped, 1U);
  EXPECT_EQ(report.messages, w.messages.size() - victim.message_count);
  EXPECT_EQ(report.attachments, 1U);
  const Reader r = Reader::open(out.bytes());
  EXPECT_TRUE(r.ok()) << r.first_error();
  EXPECT_EQ(r.read_all().size(), w.messages.size() - victim.message_count);
}

TEST(McapRecover, FilesOnDisk) {
  const auto w = write_sample(Compression::lz4);
  const std::string in = ::testing::TempDir() + "/mcap_recover_in.mcap";
  const std::string outp = ::testing::TempDir() + "/mcap_recover_out.mcap";
  {
    std::ofstream f(in, std::ios::binary);
    f.write(reinterpret_cast<const char*>(w.bytes.data()),
            static_cast<std::streamsize>(w.bytes.size() / 2));
  }
  std::remove(outp.c_str());  // an earlier run's output: recovery never overwrites
  const auto report = recover_file(in, outp);
  ASSERT_TRUE(report.ok) << report.error;
  const auto again = recover_file(in, outp);
  EXPECT_FALSE(again.ok);
  EXPECT_NE(again.error.find("File exists (EEXIST)"), std::string::npos) << again.error;
  const Reader r = Reader::open_file(outp);
  EXPECT_TRUE(r.ok()) << r.first_error();
  EXPECT_EQ(r.read_all().size(), report.messages);
  EXPECT_GT(report.messages, 0U);
  const auto same = recover_file(in, in);
  EXPECT_FALSE(same.ok);
  EXPECT_NE(same.error.find("different files"), std::string::npos);
}

TEST(McapRecover, NotAnMcapFileIsRefused) {
  const std::vector<std::uint8_t> junk(100, 0x42);
  MemoryOutput out;
  const auto report = recover(Reader::open(junk), out);
  EXPECT_FALSE(report.ok);
  EXPECT_NE(report.error.find("bad_magic"), std::string::npos) << report.error;
}

}  // namespace
}  // namespace demtrack::mcap
