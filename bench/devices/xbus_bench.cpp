// Xbus decode/encode cost per message (target ≤ 1 µs per packet).
#include <benchmark/benchmark.h>

#include "devices/xbus/xbus_config.hpp"
#include "devices/xbus/xbus_decoder.hpp"

namespace {

using namespace demtrack;

struct Null final : SampleSink {
  std::uint64_t n = 0;
  void on_imu(const ImuSample& s) override { n += s.counter.value_or(0); }
  void on_glove(const GloveSample&) override {}
};

// A typical MTi stream message: counter, time, quaternion, gyro, acc,
// mag (float32), status word — 7 items, 92 bytes of data.
xbus::OutputConfiguration typical(xbus::Precision p) {
  using xbus::DataType;
  xbus::OutputConfiguration c;
  for (const auto t : {DataType::packet_counter, DataType::sample_time_fine, DataType::quaternion,
                       DataType::rate_of_turn, DataType::acceleration, DataType::magnetic_field,
                       DataType::status_word}) {
    c.items.push_back({t, p, EarthFrame::enu, 100});
  }
  return c;
}

ImuSample sample(std::uint32_t i) {
  ImuSample s;
  s.counter = i;
  s.device_ns = 100'000LL * i;
  s.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(0.001 * i, Eigen::Vector3d::UnitZ()));
  s.gyro = Eigen::Vector3d(0.1, 0.2, 0.3);
  s.accel = Eigen::Vector3d(0, 0, 9.81);
  s.mag = Eigen::Vector3d(0.3, 0.1, -0.9);
  s.status.raw = 0x3;
  return s;
}

Packet stream_packet(xbus::Precision p, int messages) {
  xbus::DeviceResponder dev(typical(p));
  Packet pk;
  pk.transport = Transport::usb;
  pk.kind = PacketKind::usb_in;
  for (int i = 0; i < messages; ++i) {
    std::string why;
    xbus::encode(*dev.measurement(sample(static_cast<std::uint32_t>(i)), why), pk.bytes);
  }
  return pk;
}

// One USB transfer holding one MTData2 message, decoded to a sample.
void BM_XbusDecodeMessage(benchmark::State& state) {
  const auto p = static_cast<xbus::Precision>(state.range(0));
  const Packet pk = stream_packet(p, 1);
  XbusDecoder dec;
  Null sink;
  for (auto _ : state) dec.decode(pk, sink);
  benchmark::DoNotOptimize(sink.n);
  state.SetItemsProcessed(state.iterations());
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(pk.bytes.size()));
  if (dec.errors().total() != 0) state.SkipWithError("decode errors");
}
BENCHMARK(BM_XbusDecodeMessage)->DenseRange(0, 3)->ArgName("precision");

// A 64-byte-chunked stream (messages split across transfers), per message.
void BM_XbusDecodeChunked(benchmark::State& state) {
  const Packet all = stream_packet(xbus::Precision::float32, 64);
  std::vector<Packet> chunks;
  for (std::size_t off = 0; off < all.bytes.size(); off += 64) {
    Packet c = all;
    c.bytes.assign(
        all.bytes.begin() + static_cast<std::ptrdiff_t>(off),
        all.bytes.begin() + static_cast<std::ptrdiff_t>(std::min(all.bytes.size(), off + 64)));
    chunks.push_back(std::move(c));
  }
  XbusDecoder dec;
  Null sink;
  for (auto _ : state) {
    for (const auto& c : chunks) dec.decode(c, sink);
  }
  state.SetItemsProcessed(state.iterations() * 64);
  if (dec.errors().total() != 0) state.SkipWithError("decode errors");
}
BENCHMARK(BM_XbusDecodeChunked);

void BM_XbusEncodeMessage(benchmark::State& state) {
  const auto config = typical(xbus::Precision::float32);
  const ImuSample s = sample(1);
  xbus::Message m{0xFF, xbus::mid::kMtData2, {}};
  std::vector<std::uint8_t> wire;
  for (auto _ : state) {
    m.data.clear();
    benchmark::DoNotOptimize(xbus::encode_mtdata2(s, config, m.data));
    wire.clear();
    xbus::encode(m, wire);
    benchmark::DoNotOptimize(wire.data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_XbusEncodeMessage);

}  // namespace
