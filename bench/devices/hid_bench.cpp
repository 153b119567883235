// Decode cost per packet of the HID Sensor and 5DT Data Glove Ultra
// decoders (target ≤ 1 µs each), plus descriptor parsing and encoding for
// scale. Inputs are the codecs' own encodings of fixed samples.
#include <benchmark/benchmark.h>

#include <cstdint>
#include <vector>

#include "devices/glove_5dt/glove_5dt.hpp"
#include "devices/hid/hid_descriptor.hpp"
#include "devices/hid/hid_sensor.hpp"
#include "devices/hid/hid_sensor_hub.hpp"

namespace {

using namespace demtrack;

struct CountingSink final : SampleSink {
  std::uint64_t imu = 0;
  std::uint64_t glove = 0;
  double checksum = 0.0;
  void on_imu(const ImuSample& s) override {
    ++imu;
    if (s.accel) checksum += s.accel->x();
  }
  void on_glove(const GloveSample& s) override {
    ++glove;
    checksum += s.normalized[0];
  }
};

ImuSample full_sample() {
  ImuSample s;
  s.accel = Eigen::Vector3d(0.3, -9.7, 1.2);
  s.gyro = Eigen::Vector3d(0.01, 2.5, -1.0);
  s.mag = Eigen::Vector3d(20.0, -5.0, 42.0);
  s.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(1.0, Eigen::Vector3d::UnitZ()));
  s.device_ns = 123'456'789'000;
  return s;
}

// arg: the hub report id (1 accel+timestamp, 2 gyro+timestamp, 3 compass, 4 quaternion).
void BM_HidSensorDecode(benchmark::State& state) {
  auto layout = hid::HidSensorLayout::from_descriptor(hid::sensor_hub_descriptor());
  hid::HidSensorDecoder dec(std::move(*layout.layout));
  hid::CodecError e;
  Packet p;
  p.device_id = "bench-imu";
  p.bytes = *dec.layout().encode_input(static_cast<std::uint8_t>(state.range(0)), full_sample(), e);
  CountingSink sink;
  for (auto _ : state) {
    dec.decode(p, sink);
    benchmark::DoNotOptimize(sink.checksum);
  }
  if (sink.imu != static_cast<std::uint64_t>(state.iterations()))
    state.SkipWithError("decode failed");
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_HidSensorDecode)->Arg(1)->Arg(2)->Arg(3)->Arg(4);

void BM_Glove5dtDecode(benchmark::State& state) {
  const auto model = *glove_5dt_model(static_cast<std::uint16_t>(state.range(0)));
  Glove5dtDecoder dec(model);
  GloveSample g;
  for (std::size_t i = 0; i < 14; ++i)
    g.set(static_cast<GloveSensor>(i), 250.0 * static_cast<double>(i), 0.0);
  const auto bytes = encode_5dt_report(model, g);
  Packet p;
  p.device_id = "bench-glove";
  p.bytes.assign(bytes.begin(), bytes.end());
  CountingSink sink;
  for (auto _ : state) {
    dec.decode(p, sink);
    benchmark::DoNotOptimize(sink.checksum);
  }
  if (sink.glove != static_cast<std::uint64_t>(state.iterations()))
    state.SkipWithError("decode failed");
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_Glove5dtDecode)->Arg(0x0000)->Arg(0x0011);

void BM_HidSensorEncode(benchmark::State& state) {
  auto layout = hid::HidSensorLayout::from_descriptor(hid::sensor_hub_descriptor());
  const ImuSample s = full_sample();
  for (auto _ : state) {
    auto reports = layout.layout->encode(s);
    benchmark::DoNotOptimize(reports.data());
  }
  state.SetItemsProcessed(state.iterations() * 4);
}
BENCHMARK(BM_HidSensorEncode);

void BM_HidDescriptorParse(benchmark::State& state) {
  const auto bytes = hid::sensor_hub_descriptor();
  for (auto _ : state) {
    auto r = hid::parse_report_descriptor(bytes);
    benchmark::DoNotOptimize(r.descriptor);
  }
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(bytes.size()));
}
BENCHMARK(BM_HidDescriptorParse);

}  // namespace
