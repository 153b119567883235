// Packet generation of the simulated standard station (two 14-sensor
// 5DT gloves at 75 Hz, six Xsens USB IMUs at 100 Hz): how many simulated
// seconds one CPU second produces ("sim_s_per_cpu_s"), advancing in
// 10 ms steps as a daemon's loop would.
#include <benchmark/benchmark.h>

#include "sim/trainee/simulated_trainee.hpp"

namespace demtrack::sim {
namespace {

void BM_StandardStationPackets(benchmark::State& state) {
  SimulatedTrainee trainee(TraineeConfig::standard_station(1));
  constexpr std::int64_t kStep = 10'000'000;  // 10 ms
  std::int64_t now = 0;
  std::vector<Packet> out;
  std::size_t packets = 0;
  for (auto _ : state) {
    out.clear();
    now += kStep;
    trainee.advance(now, out);
    packets += out.size();
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["sim_s_per_cpu_s"] = benchmark::Counter(
      static_cast<double>(state.iterations()) * 0.01, benchmark::Counter::kIsRate);
  state.counters["packets_per_s"] =
      benchmark::Counter(static_cast<double>(packets), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_StandardStationPackets)->MinTime(2.0);

}  // namespace
}  // namespace demtrack::sim
