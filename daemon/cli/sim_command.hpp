// `demtrack sim -o OUT.mcap [--seed N] [--duration S] [--rate HZ]
// [--no-calibration | --plan full|two-pose|standard] [--motion FILE.bvh
// [--bvh-scale M] [--bvh-up y|z] [--joint-map FILE]]`: a simulated trainee (the daemon's
// default station: two 14-sensor 5DT gloves, seven Xsens USB trackers —
// three per arm and the chest) calibrated by the daemon's default plan
// (full) and recorded as fast as
// possible — raw packets, decoded samples, the fused frames (/frames, /tf)
// and the simulator's ground truth (/ground_truth) — with the pipeline
// configuration, so `demtrack replay`, `info` and `export-bvh` work on it
// and replaying it gives exactly its /frames.
//
// --motion: after the calibration plan the trainee performs a BVH clip
// instead of the scripted sessions (sim/bvh/bvh_import.hpp: rest-pose
// retargeting, C² spline; bvh_joint_names.hpp: the joint mapping, which
// --joint-map's "bvh_joint = our_joint" lines replace), for the clip's
// length (eased in and out) or --duration s, looping (each performance
// holds its last pose while the next fades in). Up is +Y, or +Z where the
// clip's spine points that way (--bvh-up says it). The ground truth is
// the retargeted clip. Clips without finger joints leave the hands to the
// scripted sessions (the glove's own motion). What the mapping leaves out
// is printed once.
//
// Log times are wall-clock ns (recording.hpp): the simulated session
// starts at the moment the command runs, or at --wall-clock NS
// (CLOCK_REALTIME ns) for a reproducible file: the same seed and
// --wall-clock give the same bytes.
//
// Exit codes: 0 written; 1 bad arguments, an unreadable or malformed BVH
// or joint map (the message names the line), or the file could not be
// written.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <optional>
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
  /// CLOCK_REALTIME ns of the simulated start; nullopt: now.
  std::optional<std::int64_t> wall_clock_ns;
  /// s of session after the calibration; nullopt: 10, or the clip's
  /// length with `motion`.
  std::optional<double> duration_s;
  double rate_hz = 100;     ///< output frames per second
  bool calibration = true;  ///< perform and run the calibration plan first
  /// The plan performed and run first (fusion::CalibrationPlan::named:
  /// standard, two-pose or full); full is the daemon's default.
  std::string plan = "full";
  std::string motion;  ///< a BVH clip to perform; empty: the scripted sessions
  /// Metres per BVH unit; nullopt: the clip's hips height onto the body's.
  std::optional<double> bvh_scale;
  /// The BVH's up axis ("y", "z"); nullopt: found from the clip's motion.
  std::optional<std::string> bvh_up;
  std::string joint_map;  ///< a joint map file replacing the automatic mapping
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
