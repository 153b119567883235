// `demtrack sim --motion CLIP.bvh` as a whole — reading and retargeting
// the BVH, the simulated station's packets, the pipeline and the MCAP
// recording — on the CMU dev clip (120 fps, 8.3 s, 30 joints), without
// the calibration plan: how many times real time it runs
// ("x_real_time", simulated seconds per wall second).
#include <benchmark/benchmark.h>

#include <filesystem>
#include <sstream>

#include "daemon/cli/sim_command.hpp"
#include "tests/source_root.hpp"

namespace demtrack::daemon {
namespace {

void BM_SimMotionCommand(benchmark::State& state) {
  const std::filesystem::path clip =
      std::filesystem::path(demtrack::test::shared_dir()) / "data/mocap/cmu_131_01.bvh";
  if (!std::filesystem::exists(clip)) {
    state.SkipWithError("no dev clip (shared/data/mocap beside the project)");
    return;
  }
  SimCommandOptions o;
  o.motion = clip.string();
  o.output = (std::filesystem::temp_directory_path() / "demtrack-sim-motion-bench.mcap").string();
  o.calibration = false;
  double simulated = 0;
  for (auto _ : state) {
    std::ostringstream out, err;
    if (run_sim_command(o, out, err) != 0) {
      state.SkipWithError(err.str().c_str());
      break;
    }
    // "… frames (S s simulated, …"
    const std::string s = out.str();
    const auto at = s.find(" s simulated");
    simulated += std::stod(s.substr(s.rfind('(', at) + 1));
  }
  std::filesystem::remove(o.output);
  state.counters["x_real_time"] = benchmark::Counter(simulated, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SimMotionCommand)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(3.0);

}  // namespace
}  // namespace demtrack::daemon
