// MCAP recording speed: raw writer throughput per compression, and the
// per-message cost of recording a 1 kHz session of 6 IMUs + 2 gloves
// (8 packets per millisecond) through the Recorder.
//
//   mcap_bench --benchmark_min_time=0.5
// Figures: items_per_second = messages/s; bytes_per_second = payload
// bytes/s; s_per_msg = time per recorded message (the overhead the
// pipeline pays per packet); file_ratio = file bytes / payload bytes.
#include <benchmark/benchmark.h>

#include <unistd.h>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "sim/mcap/mcap_writer.hpp"
#include "sim/recording/recording.hpp"

namespace {

using namespace demtrack;
using namespace demtrack::mcap;

/// Counts bytes and drops them: measures the writer, not memory growth.
class NullOutput final : public Output {
 public:
  int write(std::span<const std::uint8_t> b) override {
    bytes += b.size();
    return 0;
  }
  int truncate(std::uint64_t) override { return 0; }
  std::uint64_t bytes = 0;
};

/// Device-like payloads: a fixed header, a counter and slowly varying
/// sensor words with a little noise (compresses as real traffic does).
void fill(std::vector<std::uint8_t>& b, std::uint32_t device, std::uint32_t tick,
          std::uint32_t& noise) {
  for (std::size_t k = 0; k < b.size(); ++k) {
    noise = noise * 1664525U + 1013904223U;
    if (k < 4) {
      b[k] = static_cast<std::uint8_t>(0xFA + device + k);
    } else if (k < 8) {
      b[k] = static_cast<std::uint8_t>(tick >> (8 * (k - 4)));
    } else {
      b[k] = static_cast<std::uint8_t>(((tick / 16 + k * 31) & 0xF0) | (noise >> 28));
    }
  }
}

Compression compression_of(std::int64_t arg) { return static_cast<Compression>(arg); }

void BM_WriterThroughput(benchmark::State& state) {
  NullOutput out;
  WriterOptions o;
  o.compression = compression_of(state.range(0));
  Writer w(out, o);
  const auto ch = w.add_channel(0, "/devices/x/packets", "demtrack.packet.v1");
  std::vector<std::uint8_t> payload(64);
  std::uint32_t noise = 1;
  std::uint32_t i = 0;
  for (auto _ : state) {
    fill(payload, 0, i, noise);
    const std::uint64_t t = 1'000'000ULL * i;
    w.write_message(ch, i, t, t, payload, static_cast<std::int64_t>(t));
    ++i;
  }
  w.close();
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) * 64);
  state.counters["file_ratio"] =
      static_cast<double>(out.bytes) / (64.0 * static_cast<double>(state.iterations()));
  state.SetLabel(std::string(compression_of(state.range(0)) == Compression::none
                                 ? "none"
                                 : to_string(compression_of(state.range(0)))));
}
BENCHMARK(BM_WriterThroughput)->Arg(0)->Arg(1)->Arg(2);

// One iteration = one millisecond of a session: 6 IMU packets (48 bytes,
// USB) and 2 glove packets (40 bytes, HID).
void record_session(benchmark::State& state, std::unique_ptr<Output> out) {
  WriterOptions o;
  o.compression = compression_of(state.range(0));
  Recorder rec(std::move(out), o);
  std::vector<Packet> packets(8);
  for (int d = 0; d < 8; ++d) {
    packets[d].device_id = d < 6 ? "imu" + std::to_string(d) : "glove" + std::to_string(d - 6);
    packets[d].transport = d < 6 ? Transport::usb : Transport::hid;
    packets[d].kind = d < 6 ? PacketKind::usb_in : PacketKind::hid_input;
    packets[d].bytes.resize(d < 6 ? 48 : 40);
    rec.add_device({packets[d].device_id, packets[d].transport, d < 6 ? "xbus" : "5dt-ultra", ""});
  }
  std::uint32_t noise = 7;
  std::uint32_t tick = 0;
  std::uint64_t payload = 0;
  for (auto _ : state) {
    const std::int64_t now = 1'000'000'000 + std::int64_t{tick} * 1'000'000;
    for (std::uint32_t d = 0; d < 8; ++d) {
      Packet& p = packets[d];
      fill(p.bytes, d, tick, noise);
      p.t_ns = now + d * 1000;
      p.seq = tick;
      rec.record_packet(p, now);
      payload += p.bytes.size();
    }
    ++tick;
  }
  rec.close();
  if (!rec.writer().ok()) state.SkipWithError(rec.error().message.c_str());
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * 8);
  state.SetBytesProcessed(static_cast<std::int64_t>(payload));
  state.counters["s_per_msg"] = benchmark::Counter(
      8, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  // Share of one core the recording takes at the real 1 kHz rate.
  state.counters["core_at_1kHz"] = benchmark::Counter(
      1e-3, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.counters["file_ratio"] =
      static_cast<double>(rec.writer().bytes_written()) / static_cast<double>(payload);
  state.SetLabel(std::string(compression_of(state.range(0)) == Compression::none
                                 ? "none"
                                 : to_string(compression_of(state.range(0)))));
}

void BM_Recording1kHzMix(benchmark::State& state) {
  record_session(state, std::make_unique<NullOutput>());
}
BENCHMARK(BM_Recording1kHzMix)->Arg(0)->Arg(1)->Arg(2);

// The same into a real file (write(2) per closed chunk included).
void BM_Recording1kHzMixFile(benchmark::State& state) {
  const std::string path = "/tmp/demtrack_mcap_bench_" + std::to_string(::getpid()) + ".mcap";
  std::string err;
  auto f = FileOutput::open(path, err);
  if (!f) {
    state.SkipWithError(err.c_str());
    return;
  }
  record_session(state, std::move(f));
  std::remove(path.c_str());
}
BENCHMARK(BM_Recording1kHzMixFile)->Arg(0)->Arg(1)->Arg(2);

}  // namespace
