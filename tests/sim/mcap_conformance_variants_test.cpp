// The reader against the layouts of the official MCAP conformance suite
// (foxglove/mcap, tests/conformance, MIT): its "OneMessage" and
// "TenMessages" inputs (schema 1 "Example" encoding "c" data {4,5,6};
// channel 1 "example", encoding "a", metadata {foo: bar}; messages of
// channel 1 with data {1,2,3}) written with every combination of the
// features ch (chunked), mx (message indexes), chx (chunk indexes), st
// (statistics) and sum (schemas and channels repeated in the summary).
// The files are rebuilt here from those facts with our own record encoder
// (no file of the suite is copied). Every variant is valid: the spec makes
// the summary section and each of its groups optional, and the reference
// readers accept all of them. Chunked files without chunk indexes were
// reported bad_index ("summary has 0 chunk indexes") before.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "sim/mcap/mcap_reader.hpp"
#include "sim/mcap/mcap_records.hpp"

namespace demtrack::mcap {
namespace {

using records::Bytes;

struct Features {
  bool ch = false;
  bool mx = false;
  bool chx = false;
  bool st = false;
  bool sum = false;
  std::string name() const {
    std::string n = "variant";
    for (const auto& [on, f] : {std::pair{ch, "ch"}, std::pair{mx, "mx"}, std::pair{chx, "chx"},
                                std::pair{st, "st"}, std::pair{sum, "sum"}})
      if (on) n += std::string("-") + f;
    return n;
  }
};

Schema example_schema() { return {1, "Example", "c", {4, 5, 6}}; }
Channel example_channel() { return {1, 1, "example", "a", {{"foo", "bar"}}}; }

// One file of the suite's layout: magic, Header, the data (in one chunk
// with "ch"), message indexes ("mx"), DataEnd, the summary groups the
// features ask for, Footer, magic.
Bytes build(const Features& f, int messages) {
  Bytes out(kMagic.begin(), kMagic.end());
  records::encode(out, Header{"", ""});
  Bytes data;
  records::encode(data, example_schema());
  records::encode(data, example_channel());
  MessageIndex index{1, {}};
  const std::uint8_t payload[3] = {1, 2, 3};
  for (int i = 0; i < messages; ++i) {
    const auto t = 2 + static_cast<std::uint64_t>(i);
    index.records.push_back({t, data.size()});
    records::encode_message(data, 1, static_cast<std::uint32_t>(10 + i), t, t - 1, payload);
  }
  ChunkIndex ci;
  if (f.ch) {
    ChunkHeader h;
    h.message_start_time = 2;
    h.message_end_time = 1 + static_cast<std::uint64_t>(messages);
    h.uncompressed_size = data.size();
    h.compressed_size = data.size();
    ci.chunk_start_offset = out.size();
    records::encode_chunk(out, h, data);
    ci.chunk_length = out.size() - ci.chunk_start_offset;
    ci.message_start_time = h.message_start_time;
    ci.message_end_time = h.message_end_time;
    ci.compressed_size = ci.uncompressed_size = data.size();
    if (f.mx) {
      ci.message_index_offsets[1] = out.size();
      records::encode(out, index);
      ci.message_index_length = out.size() - ci.message_index_offsets[1];
    }
  } else {
    out.insert(out.end(), data.begin(), data.end());
  }
  records::encode_data_end(out, 0);
  const std::uint64_t summary_start = out.size();
  if (f.sum) {
    records::encode(out, example_schema());
    records::encode(out, example_channel());
  }
  if (f.st) {
    Statistics st;
    st.message_count = static_cast<std::uint64_t>(messages);
    st.schema_count = 1;
    st.channel_count = 1;
    st.chunk_count = f.ch ? 1 : 0;
    st.message_start_time = 2;
    st.message_end_time = 1 + static_cast<std::uint64_t>(messages);
    st.channel_message_counts[1] = static_cast<std::uint64_t>(messages);
    records::encode(out, st);
  }
  if (f.chx && f.ch) records::encode(out, ci);
  Footer footer;
  footer.summary_start = out.size() > summary_start ? summary_start : 0;
  records::encode(out, footer);
  out.insert(out.end(), kMagic.begin(), kMagic.end());
  return out;
}

std::vector<Features> every_variant() {
  std::vector<Features> v;
  for (int bits = 0; bits < 32; ++bits) {
    const Features f{(bits & 1) != 0, (bits & 2) != 0, (bits & 4) != 0, (bits & 8) != 0,
                     (bits & 16) != 0};
    if (!f.ch && (f.mx || f.chx)) continue;  // indexes exist only for chunks
    v.push_back(f);
  }
  return v;
}

TEST(McapConformanceVariants, EveryVariantIsReadWhole) {
  for (const int messages : {1, 10}) {
    for (const Features& f : every_variant()) {
      SCOPED_TRACE(f.name() + (messages == 1 ? " OneMessage" : " TenMessages"));
      const Bytes file = build(f, messages);
      const Reader r = Reader::open(file);
      EXPECT_TRUE(r.ok()) << r.first_error();
      const auto all = r.read_all();
      ASSERT_EQ(all.size(), static_cast<std::size_t>(messages));
      EXPECT_EQ(all.front().sequence, 10U);
      EXPECT_EQ(all.back().log_time, 1 + static_cast<std::uint64_t>(messages));
      EXPECT_EQ(all.front().data, (std::vector<std::uint8_t>{1, 2, 3}));
      EXPECT_EQ(r.channels().at(1), example_channel());
      EXPECT_EQ(r.schemas().at(1), example_schema());
    }
  }
}

TEST(McapConformanceVariants, ChunksWithoutASummaryAreAWarningNotDamage) {
  const Bytes file = build({.ch = true, .mx = true}, 10);
  const Reader r = Reader::open(file);
  ASSERT_TRUE(r.ok()) << r.first_error();
  EXPECT_EQ(r.warning_count(), 1U);
  ASSERT_EQ(r.warning_count(ReadWarningKind::no_summary), 1U);
  EXPECT_EQ(r.warnings()[0].offset, file.size() - kFooterTailSize);
  EXPECT_NE(r.warnings()[0].message.find("1 chunks found by scanning"), std::string::npos)
      << r.warnings()[0].message;
}

TEST(McapConformanceVariants, SummaryWithoutChunkIndexesIsAWarningNotDamage) {
  const Bytes file = build({.ch = true, .mx = true, .st = true, .sum = true}, 10);
  const Reader r = Reader::open(file);
  ASSERT_TRUE(r.ok()) << r.first_error();
  ASSERT_EQ(r.warning_count(ReadWarningKind::no_chunk_indexes), 1U);
  EXPECT_EQ(r.warning_count(), 1U);
  EXPECT_EQ(r.warnings()[0].offset, r.summary()->summary_start);
}

TEST(McapConformanceVariants, CompleteIndexesAndUnchunkedFilesHaveNoWarning) {
  for (const Features& f : {Features{.ch = true, .mx = true, .chx = true, .st = true, .sum = true},
                            Features{}, Features{.st = true, .sum = true}}) {
    SCOPED_TRACE(f.name());
    const Reader r = Reader::open(build(f, 1));
    EXPECT_TRUE(r.ok()) << r.first_error();
    EXPECT_EQ(r.warning_count(), 0U);
  }
}

TEST(McapConformanceVariants, ASummaryIndexingOnlySomeChunksIsStillDamage) {
  // Two chunks, one chunk index: the index lies about the file.
  Bytes one = build({.ch = true, .mx = true, .chx = true}, 1);
  const Reader single = Reader::open(one);
  ASSERT_TRUE(single.ok()) << single.first_error();
  const ChunkInfo& c = single.chunks()[0];
  // Duplicate the chunk and its message index right after themselves.
  const auto begin = static_cast<std::ptrdiff_t>(c.offset);
  const auto end = static_cast<std::ptrdiff_t>(c.offset + c.length + c.message_index_length);
  const Bytes copy(one.begin() + begin, one.begin() + end);
  one.insert(one.begin() + end, copy.begin(), copy.end());
  // The summary moved by the copy's size: so does the footer's
  // summary_start (the first field of the footer's content).
  const std::size_t footer_content = one.size() - kMagic.size() - kFooterContentSize;
  std::uint64_t start = 0;
  for (int i = 0; i < 8; ++i)
    start |= static_cast<std::uint64_t>(one[footer_content + static_cast<std::size_t>(i)])
             << (8 * i);
  start += copy.size();
  for (int i = 0; i < 8; ++i)
    one[footer_content + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(start >> (8 * i));
  const Reader r = Reader::open(one);
  EXPECT_EQ(r.error_count(ReadErrorKind::bad_index), 1U) << r.first_error();
  EXPECT_NE(r.first_error().find("summary has 1 chunk indexes, file has 2 chunks"),
            std::string::npos)
      << r.first_error();
  EXPECT_EQ(r.warning_count(), 0U);
  EXPECT_EQ(r.read_all().size(), 2U);
}

}  // namespace
}  // namespace demtrack::mcap
