// Replay speed and recording overhead on the standard station (two
// 14-sensor gloves, six Xsens USB IMUs: both arms and hands), 10 s of
// simulated session recorded in memory.
//
//   BM_Replay/<period ns>    open + replay as fast as possible through
//                            decode and fusion (frames assembled on the
//                            frame worker); counter "rtf" = recorded
//                            seconds per wall second (real-time factor)
//   BM_ReplayOneThread/<p>   the same on one thread: frames assembled inline,
//                            chunks decompressed by the scan
//   BM_ReplayDecodeOnly      the same with a 1 s output period: decode and
//                            sample intake only (frames ≈ free); the gap to
//                            BM_Replay is the per-frame (Fuser::frame_at) cost
//   BM_ReplaySerialOpen/<p>  BM_Replay with the reader's chunk decompression
//                            on one thread (ReaderOptions::threads = 1)
//   BM_ReplayOpen/<threads>  reading the recording and extracting its
//                            packets, chunks decompressed on 1 or 2 threads
//   BM_RecordPacket          Recorder::record_packet per packet (zstd, memory)
//   BM_PipelinePush          Pipeline::push per packet at 100 Hz output
#include <benchmark/benchmark.h>

#include <map>
#include <stdexcept>

#include "devices/profiles/device_profile.hpp"
#include "sim/recording/recorded_pipeline.hpp"
#include "sim/recording/recording.hpp"
#include "sim/recording/replay_source.hpp"
#include "sim/trainee/simulated_trainee.hpp"
#include "sim/trainee/trainee_pipeline_config.hpp"

namespace {

using namespace demtrack;

constexpr std::int64_t kStart = 1'000'000'000;
constexpr double kSeconds = 10;

struct Data {
  PipelineConfig config;
  std::map<std::string, std::string> attached;
  std::vector<Packet> packets;
  std::vector<std::uint8_t> recording;  // with a 100 Hz output period
};

std::vector<std::uint8_t> record(const Data& d, std::int64_t period_ns) {
  auto mem = std::make_unique<mcap::MemoryOutput>();
  mcap::MemoryOutput* raw = mem.get();
  mcap::Recorder rec(std::move(mem), {});
  PipelineConfig c = d.config;
  c.output_period_ns = period_ns;
  std::string error;
  if (!sim::record_pipeline(rec, c, d.attached, {}, kStart, error)) throw std::runtime_error(error);
  for (const Packet& p : d.packets) rec.record_packet(p, p.t_ns);
  rec.close();
  return raw->bytes();
}

const Data& data() {
  static const Data d = [] {
    Data out;
    sim::TraineeConfig tc = sim::TraineeConfig::standard_station(1);
    tc.start_ns = kStart;
    tc.session_s = kSeconds;
    sim::SimulatedTrainee t(tc);
    out.config = sim::trainee_pipeline_config(t, 10'000'000);  // the daemon's default 100 Hz
    for (const auto& s : t.devices()) out.attached[s.slot] = s.device_id;
    for (std::int64_t now = kStart; now <= kStart + static_cast<std::int64_t>(kSeconds * 1e9);
         now += 10'000'000) {
      t.advance(now, out.packets);
    }
    out.recording = record(out, out.config.output_period_ns);
    return out;
  }();
  return d;
}

void replay(benchmark::State& state, std::int64_t period_ns, bool worker = true,
            unsigned reader_threads = 2) {
  const std::vector<std::uint8_t> file = record(data(), period_ns);
  std::uint64_t frames = 0;
  mcap::ReaderOptions ro;
  ro.threads = reader_threads;
  for (auto _ : state) {
    const mcap::Reader r = mcap::Reader::open(file, ro);
    std::string error;
    sim::ReplayOptions o;
    o.speed = 0;
    o.assemble_on_worker = worker;
    auto src = sim::ReplaySource::open(r, o, error);
    if (!src) {
      state.SkipWithError(error.c_str());
      return;
    }
    frames += src->run([](const fusion::Frame& f) { benchmark::DoNotOptimize(f.t_ns); });
  }
  const auto n = static_cast<double>(state.iterations());
  state.counters["rtf"] = benchmark::Counter(kSeconds * n, benchmark::Counter::kIsRate);
  state.counters["frames"] = static_cast<double>(frames) / n;
  state.counters["packets"] = static_cast<double>(data().packets.size());
  state.counters["ns_per_packet"] =
      benchmark::Counter(static_cast<double>(data().packets.size()) * n,
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

// Wall time: with the frame worker two threads work (rates are per wall second).
void BM_Replay(benchmark::State& state) { replay(state, state.range(0)); }
BENCHMARK(BM_Replay)->Arg(10'000'000)->Arg(1'000'000)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_ReplaySerialOpen(benchmark::State& state) { replay(state, state.range(0), true, 1); }
BENCHMARK(BM_ReplaySerialOpen)->Arg(10'000'000)->Unit(benchmark::kMillisecond)->UseRealTime();

// Everything on one thread: frames assembled inline, chunks decompressed by the scan.
void BM_ReplayOneThread(benchmark::State& state) { replay(state, state.range(0), false, 1); }
BENCHMARK(BM_ReplayOneThread)
    ->Arg(10'000'000)
    ->Arg(1'000'000)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_ReplayDecodeOnly(benchmark::State& state) { replay(state, 1'000'000'000); }
BENCHMARK(BM_ReplayDecodeOnly)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_ReplayOpen(benchmark::State& state) {
  mcap::ReaderOptions ro;
  ro.threads = static_cast<unsigned>(state.range(0));
  for (auto _ : state) {
    const mcap::Reader r = mcap::Reader::open(data().recording, ro);
    std::string error;
    auto src = sim::ReplaySource::open(r, {}, error);
    benchmark::DoNotOptimize(src.get());
  }
  state.counters["rtf"] = benchmark::Counter(kSeconds * static_cast<double>(state.iterations()),
                                             benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ReplayOpen)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_RecordPacket(benchmark::State& state) {
  const auto& packets = data().packets;
  std::size_t i = 0;
  auto rec = std::make_unique<mcap::Recorder>(std::make_unique<mcap::MemoryOutput>(),
                                              mcap::WriterOptions{});
  for (auto _ : state) {
    // The copy is measured too, as in BM_PipelinePush, so the two compare.
    Packet p = packets[i];
    benchmark::DoNotOptimize(rec->record_packet(p, p.t_ns));
    if (++i == packets.size()) {  // a fresh file: times must not go back
      i = 0;
      state.PauseTiming();
      rec = std::make_unique<mcap::Recorder>(std::make_unique<mcap::MemoryOutput>(),
                                             mcap::WriterOptions{});
      state.ResumeTiming();
    }
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}
BENCHMARK(BM_RecordPacket);

void BM_PipelinePush(benchmark::State& state) {
  const auto& packets = data().packets;
  std::string error;
  const auto make = [&] {
    auto p = Pipeline::create(data().config, error);
    for (const auto& [slot, id] : data().attached) p->attach(slot, id);
    return p;
  };
  auto pipe = make();
  std::size_t i = 0;
  std::uint64_t frames = 0;
  const Pipeline::FrameCallback cb = [&](const fusion::Frame&) { ++frames; };
  for (auto _ : state) {
    Packet p = packets[i];
    pipe->push(p, cb);
    if (++i == packets.size()) {
      i = 0;
      state.PauseTiming();
      pipe = make();
      state.ResumeTiming();
    }
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
  state.counters["frames_per_packet"] =
      static_cast<double>(frames) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_PipelinePush);

}  // namespace
