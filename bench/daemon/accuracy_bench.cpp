// `demtrack accuracy` on a 60 s `demtrack sim` session (seed 101, the
// standard station, 100 Hz frames; 68.8 s recorded with the calibration):
//
//   BM_Accuracy/<json>   the whole command: reading and validating the file,
//                        decoding /frames and /ground_truth, pairing, scoring,
//                        printing (table 0, JSON 1); counter "rtf" = recorded
//                        seconds per wall second (× real time)
#include <benchmark/benchmark.h>

#include <unistd.h>
#include <filesystem>
#include <sstream>
#include <stdexcept>
#include <string>

#include "daemon/cli/accuracy_command.hpp"
#include "daemon/cli/sim_command.hpp"
#include "fusion/calibration_procedure.hpp"

namespace {

using namespace demtrack;

constexpr double kSessionS = 60;

struct Recording {
  std::string path;
  double seconds = 0;  // recorded, calibration included
  ~Recording() { std::filesystem::remove(path); }
};

const Recording& recording() {
  static const Recording r = [] {
    Recording out;
    out.path = (std::filesystem::temp_directory_path() /
                ("demtrack-accuracy-bench-" + std::to_string(::getpid()) + ".mcap"))
                   .string();
    daemon::SimCommandOptions o;
    o.output = out.path;
    o.seed = 101;
    o.duration_s = kSessionS;
    std::ostringstream sink, err;
    if (daemon::run_sim_command(o, sink, err) != 0) throw std::runtime_error(err.str());
    out.seconds = kSessionS + fusion::CalibrationPlan::standard().duration_s();
    return out;
  }();
  return r;
}

void BM_Accuracy(benchmark::State& state) {
  const Recording& r = recording();
  daemon::AccuracyOptions o;
  o.input = r.path;
  o.json = state.range(0) != 0;
  for (auto _ : state) {
    std::ostringstream out, err;
    if (daemon::run_accuracy(o, out, err) != 0) {
      state.SkipWithError(err.str().c_str());
      break;
    }
    benchmark::DoNotOptimize(out.str().size());
  }
  state.counters["rtf"] =
      benchmark::Counter(r.seconds, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_Accuracy)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
