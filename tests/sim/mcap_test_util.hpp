// Shared helpers for the MCAP suites: a deterministic small recording.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "sim/mcap/mcap_reader.hpp"
#include "sim/mcap/mcap_writer.hpp"

namespace demtrack::mcap::testing {

struct Written {
  std::vector<std::uint8_t> bytes;
  std::vector<Message> messages;  ///< in write order
  std::vector<ChunkIndex> chunks;
  Statistics stats;
};

/// Reader options of the streaming reader (chunks read on demand), on
/// `threads` threads (1: no read-ahead; the default as ReaderOptions has it).
inline ReaderOptions streaming(unsigned threads = ReaderOptions{}.threads) {
  ReaderOptions o;
  o.streaming = true;
  o.threads = threads;
  return o;
}

/// A file written by hand: closed, and the same bytes before close().
struct WrittenFile {
  std::vector<std::uint8_t> finished;  ///< closed: summary and chunk indexes
  std::vector<std::uint8_t> cut;       ///< before close(): no summary
  std::vector<Message> messages;       ///< in the order written
};

/// Pseudo-random but fixed payloads (xorshift), so tests need no RNG state.
inline std::vector<std::uint8_t> payload(std::uint32_t seed, std::size_t n) {
  std::vector<std::uint8_t> v(n);
  std::uint32_t x = seed * 2654435761U + 1U;
  for (auto& b : v) {
    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    b = static_cast<std::uint8_t>(x);
  }
  return v;
}

/// Three channels, `count` messages at 1 kHz with a little jitter out of
/// order across channels, chunks closed every `chunk_size` bytes, one
/// attachment and one metadata record.
inline Written write_sample(Compression c, int count = 300, std::uint64_t chunk_size = 2048) {
  auto out = std::make_unique<MemoryOutput>();
  MemoryOutput* mem = out.get();
  WriterOptions o;
  o.compression = c;
  o.chunk_size = chunk_size;
  o.max_chunk_age_ns = 1'000'000'000;
  Written w;
  {
    Writer writer(std::move(out), o);
    const auto s1 =
        writer.add_schema("demtrack.Test", "jsonschema", std::string_view("{\"type\":\"object\"}"));
    const auto c1 = writer.add_channel(s1, "/a", "json", {{"k", "v"}});
    const auto c2 = writer.add_channel(s1, "/b", "json");
    const auto c3 = writer.add_channel(0, "/raw", "demtrack.binary", {{"device_id", "dev0"}});
    writer.write_metadata({"demtrack.recording", {{"version", "1"}, {"host", "test"}}});
    const std::uint16_t chans[3] = {c1, c2, c3};
    for (int i = 0; i < count; ++i) {
      const std::uint16_t ch = chans[i % 3];
      // Channel /b runs 500 µs behind: log times interleave out of file order.
      const std::uint64_t t = 1'000'000'000ULL + static_cast<std::uint64_t>(i) * 1'000'000ULL -
                              (ch == c2 ? 1'500'000ULL : 0);
      Message m{ch, static_cast<std::uint32_t>(i), t, t + 7,
                payload(static_cast<std::uint32_t>(i), 1 + (i * 37) % 90)};
      writer.write_message(m.channel_id, m.sequence, m.log_time, m.publish_time, m.data,
                           static_cast<std::int64_t>(t));
      w.messages.push_back(std::move(m));
      if (i == count / 2)
        writer.write_attachment(
            {t, 12345, "config/demtrack.toml", "application/toml", payload(99, 300)});
    }
    writer.close();
    w.chunks = writer.chunk_indexes();
    w.stats = writer.statistics();
    w.bytes = mem->bytes();  // before the writer (which owns mem) goes
  }
  return w;
}

}  // namespace demtrack::mcap::testing
