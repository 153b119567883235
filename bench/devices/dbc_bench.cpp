// DBC-driven CAN decode cost per frame (target ≤ 1 µs; a saturated
// 1 Mbit/s bus carries ≲ 9 000 frames/s, so 1 µs/frame < 1 % of a core).
#include <benchmark/benchmark.h>

#include <filesystem>

#include "devices/dbc/dbc_parser.hpp"
#include "devices/dbc/mti_can_decoder.hpp"
#include "tests/source_root.hpp"

namespace {

using namespace demtrack;

const std::string kDbc =
    (std::filesystem::path(demtrack::test::source_root()) / "devices/dbc/xsens_mti680.dbc")
        .string();

std::shared_ptr<const dbc::Database> database() {
  auto r = dbc::parse_file(kDbc);
  if (!r.database) return nullptr;
  return std::make_shared<const dbc::Database>(std::move(*r.database));
}

struct Null final : SampleSink {
  std::uint64_t n = 0;
  void on_imu(const ImuSample& s) override {
    n += static_cast<std::uint64_t>(s.device_ns.value_or(0));
  }
  void on_glove(const GloveSample&) override {}
};

// Generic codec: one 3-signal Motorola int16 frame to physical values.
void BM_DbcDecodeFrame(benchmark::State& state) {
  const auto db = database();
  if (!db) return state.SkipWithError("DBC did not parse");
  const dbc::Codec codec(*db);
  const std::vector<std::uint8_t> frame = {0x02, 0x00, 0xFE, 0x00, 0x00, 0x80};
  std::vector<dbc::SignalValue> out;
  DecodeErrors errors;
  for (auto _ : state) {
    codec.decode(0x32, frame, out, errors);
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_DbcDecodeFrame);

// mti-can: a full group (SampleTime, GroupCounter, StatusWord, Quaternion,
// RateOfTurn, Acceleration, MagneticField) into one ImuSample, per frame.
void BM_MtiCanDecodeGroup(benchmark::State& state) {
  const auto db = database();
  if (!db) return state.SkipWithError("DBC did not parse");
  std::string why;
  auto layout = MtiCanLayout::bind(db, why);
  MtiCanEncoder enc(
      *layout, {MtiCanMessage::sample_time, MtiCanMessage::group_counter,
                MtiCanMessage::status_word, MtiCanMessage::quaternion, MtiCanMessage::rate_of_turn,
                MtiCanMessage::acceleration, MtiCanMessage::magnetic_field});
  std::vector<Packet> frames;
  ImuSample s;
  s.device_ns = 10'000'000;
  s.counter = 1;
  s.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitX()));
  s.gyro = Eigen::Vector3d(0.1, 0.2, 0.3);
  s.accel = Eigen::Vector3d(0, 0, 9.81);
  s.mag = Eigen::Vector3d(0.2, 0.1, 0.9);
  for (int i = 0; i < 16; ++i) {
    s.device_ns = *s.device_ns + 10'000'000;
    if (!enc.encode(s, frames).empty()) return state.SkipWithError("encode failed");
  }
  MtiCanDecoder dec(*layout);
  Null sink;
  for (auto _ : state) {
    for (const auto& f : frames) dec.decode(f, sink);
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(frames.size()));
  if (dec.errors().total() != 0) state.SkipWithError("decode errors");
}
BENCHMARK(BM_MtiCanDecodeGroup);

void BM_DbcParseMti680(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(dbc::parse_file(kDbc));
}
BENCHMARK(BM_DbcParseMti680);

}  // namespace
