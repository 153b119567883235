// `demtrack sim -o OUT.mcap [--seed N] [--duration S] [--rate HZ]
// [--no-calibration]`: a simulated trainee (the standard station: two
// 14-sensor 5DT gloves, six Xsens USB trackers) recorded as fast as
// possible — raw packets, decoded samples, the fused frames (/frames, /tf)
// and the simulator's ground truth (/ground_truth) — with the pipeline
// configuration, so `demtrack replay`, `info` and `export-bvh` work on it
// and replaying it gives exactly its /frames.
//
// Exit codes: 0 written; 1 bad arguments or the file could not be written.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <string>

#include "fusion/frame.hpp"
#include "sim/motion/ground_truth.hpp"

namespace CLI {
class App;
}

namespace demtrack::daemon {

struct SimCommandOptions {
  std::string output;
  std::uint64_t seed = 1;
  double duration_s = 10;   ///< of the session after the calibration
  double rate_hz = 100;     ///< output frames per second
  bool calibration = true;  ///< perform and run the standard calibration plan first
};

/// The truth as a frame: per joint the local pose (rest offset, true
/// rotation) as DEM, the true angular velocity relative to the parent
/// (twist.ang; twist.lin is left zero: the skeleton has no prismatic
/// joints, so the local linear part is ω × t, not recorded here), world
/// pose and velocities; every joint valid and exact.
fusion::Frame truth_frame(const sim::TruthFrame& truth, const skel::Skeleton& skeleton,
                          std::int64_t t_ns);

int run_sim_command(const SimCommandOptions& options, std::ostream& out, std::ostream& err);

void add_sim_command(CLI::App& app, int& exit_code);

}  // namespace demtrack::daemon
