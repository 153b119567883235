// The whole pipeline on a station of 6 Xbus IMUs at 100 Hz and two
// 14-sensor 5DT gloves at 75 Hz (tests/devices/pipeline_station.hpp):
//  - BM_PipelinePackets: decode + push only (1 s output period, so one
//    frame per simulated second): cost per packet;
//  - BM_PipelineStation1kHz: the same packets with 1 kHz output: CPU per
//    simulated second and the real-time factor;
//  - BM_PipelineFrames: the frames alone (advance_to over the stream's
//    second half, the IMUs predicted/held): cost per frame.
// Each iteration runs a fresh, calibrated pipeline over 10 simulated s.
#include <benchmark/benchmark.h>

#include "devices/pipeline/pipeline.hpp"
#include "tests/devices/pipeline_station.hpp"

namespace {

using namespace demtrack;
using pipeline_test::Station;

constexpr std::int64_t kT0 = 1'000'000'000;
constexpr std::int64_t kSimulatedNs = 10'000'000'000;  // 10 s per iteration
constexpr double kSimulatedS = 10.0;

const std::vector<Packet>& station_packets() {
  static const std::vector<Packet> packets = Station{}.packets(kT0, kT0 + kSimulatedNs);
  return packets;
}

// A pipeline with every device attached and an N-pose calibration
// applied from the first 0.5 s of the stream, so the IMUs drive joints.
std::unique_ptr<Pipeline> calibrated_pipeline(std::int64_t period_ns) {
  const Station st;
  PipelineConfig c = st.config();
  c.output_period_ns = period_ns;
  std::string error;
  auto p = Pipeline::create(c, error);
  if (!p) throw std::runtime_error(error);
  st.attach(*p);
  return p;
}

void calibrate(Pipeline& p, std::size_t& next_packet) {
  const auto& packets = station_packets();
  const std::int64_t at = kT0 + 500'000'000;
  while (next_packet < packets.size() && packets[next_packet].t_ns <= at) {
    p.push(packets[next_packet++], nullptr);
  }
  p.fuser().calibrate(anat::n_pose(), at);
}

void run_stream(benchmark::State& state, std::int64_t period_ns) {
  const auto& packets = station_packets();
  std::uint64_t frames = 0, packets_pushed = 0;
  std::uint64_t checksum = 0;
  const auto on_frame = [&](const fusion::Frame& f) { checksum += f.seq; };
  for (auto _ : state) {
    state.PauseTiming();
    auto p = calibrated_pipeline(period_ns);
    std::size_t i = 0;
    calibrate(*p, i);
    const std::uint64_t frames_before = p->counters().frames;
    const std::size_t first = i;
    state.ResumeTiming();
    for (; i < packets.size(); ++i) p->push(packets[i], on_frame);
    p->advance_to(kT0 + kSimulatedNs, on_frame);
    state.PauseTiming();
    frames += p->counters().frames - frames_before;
    packets_pushed += packets.size() - first;
    if (p->counters().late_packets != 0 || p->fuser().counters().rejected_samples != 0) {
      state.SkipWithError("the station stream was not clean");
    }
    p.reset();
    state.ResumeTiming();
  }
  benchmark::DoNotOptimize(checksum);
  // The timed part covers the stream after the 0.5 s calibration prelude.
  const double timed_s = kSimulatedS - 0.5;
  const auto n = static_cast<double>(state.iterations());
  state.counters["packets"] = benchmark::Counter(static_cast<double>(packets_pushed) / n);
  state.counters["frames"] = benchmark::Counter(static_cast<double>(frames) / n);
  // Rates divide by the measured (CPU) time: packets/s and the real-time factor.
  state.counters["s_per_packet"] =
      benchmark::Counter(static_cast<double>(packets_pushed),
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["s_per_frame"] = benchmark::Counter(
      static_cast<double>(frames), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["realtime_factor"] = benchmark::Counter(timed_s * n, benchmark::Counter::kIsRate);
  state.counters["cpu_s_per_sim_s"] =
      benchmark::Counter(timed_s * n, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

void BM_PipelinePackets(benchmark::State& state) { run_stream(state, 1'000'000'000); }
BENCHMARK(BM_PipelinePackets)->Unit(benchmark::kMillisecond);

void BM_PipelineStation1kHz(benchmark::State& state) { run_stream(state, 1'000'000); }
BENCHMARK(BM_PipelineStation1kHz)->Unit(benchmark::kMillisecond);

// Frames only: the packets of the first 1 s (calibration at 0.5 s), then
// 1000 frames over the following 1 s of ticks with all tracks fed: the
// packets of that second are pushed untimed in 1 ms slices between them.
void BM_PipelineFrames(benchmark::State& state) {
  const auto& packets = station_packets();
  std::uint64_t frames = 0;
  std::uint64_t checksum = 0;
  const auto on_frame = [&](const fusion::Frame& f) { checksum += f.seq; };
  for (auto _ : state) {
    state.PauseTiming();
    auto p = calibrated_pipeline(1'000'000);
    std::size_t i = 0;
    calibrate(*p, i);
    std::int64_t t = ((kT0 + 500'000'000) / 1'000'000 + 1) * 1'000'000;
    const std::uint64_t before = p->counters().frames;
    for (int k = 0; k < 1000; ++k, t += 1'000'000) {
      // Packets up to t (untimed), then the tick at t (timed).
      while (i < packets.size() && packets[i].t_ns <= t) p->push(packets[i++], nullptr);
      state.ResumeTiming();
      p->advance_to(t, on_frame);
      state.PauseTiming();
    }
    frames += p->counters().frames - before;
    p.reset();
    state.ResumeTiming();
  }
  benchmark::DoNotOptimize(checksum);
  state.counters["frames"] =
      benchmark::Counter(static_cast<double>(frames) / static_cast<double>(state.iterations()));
  state.counters["s_per_frame"] = benchmark::Counter(
      static_cast<double>(frames), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_PipelineFrames)->Unit(benchmark::kMillisecond);

}  // namespace
