// libFuzzer target: the MCAP reader, message iteration, the recording
// layer's decoders and recovery on arbitrary bytes. Besides "no crash, no
// sanitizer report, no huge allocation", it checks one property: whatever
// recover() writes must itself read back without a single error.
#include <cstddef>
#include <cstdint>
#include <span>

#include "sim/mcap/mcap_reader.hpp"
#include "sim/mcap/mcap_recover.hpp"
#include "sim/recording/recording.hpp"

namespace {

using namespace demtrack::mcap;

std::uint64_t touch(const Reader& r, Order order) {
  std::uint64_t sum = 0;
  r.for_each_message(order, [&](const MessageRef& m) {
    for (const auto b : m.data) sum += b;
    std::string err;
    const auto& enc = m.channel->message_encoding;
    if (enc == "demtrack.packet.v1") (void)decode_packet(m.data, "fuzz", err);
    // Each decoder on every message: protobuf and the v1 layouts alike.
    const std::string& topic = m.channel->topic;
    if (topic.ends_with("/imu")) (void)decode_imu_sample(enc, m.data, "fuzz", err);
    if (topic.ends_with("/glove")) (void)decode_glove_sample(enc, m.data, "fuzz", err);
    if (topic == "/frames" || topic == "/ground_truth") (void)decode_frame(enc, m.data, err);
    if (topic == "/events") (void)decode_event(enc, m.data, err);
    return true;
  });
  return sum;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::uint8_t> bytes(data, size);
  // Even-sized inputs skip CRC checks so the fuzzer can reach the parsers
  // behind them (chunk records, indexes, summary) with mutated content.
  ReaderOptions o;
  o.max_chunk_bytes = 8u << 20;
  o.max_errors_kept = 32;
  o.validate_crcs = (size & 1) != 0;
  const Reader r = Reader::open(bytes, o);
  // The tolerated omissions are claimed only for files that have chunks and
  // no chunk index at all (a summary indexing some of them is damage).
  if (r.warning_count() > 0 &&
      (r.chunks().empty() || !r.summary() || !r.summary()->chunk_indexes.empty()))
    __builtin_trap();
  touch(r, Order::file);
  touch(r, Order::log_time);
  std::string err;
  for (std::size_t i = 0; i < r.chunks().size() && i < 4; ++i) {
    std::vector<std::uint8_t> buf;
    (void)r.load_chunk(i, buf, err);
  }

  MemoryOutput out;
  const auto report = recover(r, out);
  if (report.ok) {
    const Reader again = Reader::open(out.bytes());
    if (!again.ok() || again.scanned_statistics().message_count != report.messages)
      __builtin_trap();
  }
  return 0;
}
