#include "daemon/cli/sim_command.hpp"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>
#include <thread>
#include <vector>

#include "daemon/cli/progress_bar.hpp"
#include "daemon/config/daemon_config.hpp"
#include "daemon/station/recording_sink.hpp"
#include "daemon/station/sim_source.hpp"
#include "devices/pipeline/pipeline.hpp"
#include "devices/text_file.hpp"
#include "fusion/calibration_procedure.hpp"
#include "sim/bvh/bvh_import.hpp"
#include "sim/bvh/bvh_joint_names.hpp"
#include "sim/bvh/bvh_up_axis.hpp"
#include "sim/motion/clip_motion.hpp"
#include "sim/recording/recorded_pipeline.hpp"
#include "sim/trainee/simulated_trainee.hpp"

namespace demtrack::daemon {

namespace {

constexpr std::int64_t kStartNs = 1'000'000'000;  // host time of motion time 0
constexpr std::int64_t kStepNs = 5'000'000;       // trainee advance step

std::int64_t period_for(double rate_hz) {
  return static_cast<std::int64_t>(std::llround(1e9 / rate_hz));
}

std::string join(const std::vector<std::string>& names) {
  std::string s;
  for (const std::string& n : names) s += (s.empty() ? "" : ", ") + n;
  return s;
}

// The clip of --motion on skeleton `s`, its mapping reported to `out`;
// nullptr with the message (file, line, reason) in `err`.
std::shared_ptr<const sim::BvhMotion> load_clip(const SimCommandOptions& o, const skel::Skeleton& s,
                                                std::ostream& out, std::ostream& err) {
  std::string error;
  const auto text = read_text_file(o.motion, kMaxBvhFileBytes, error);
  if (!text) {
    err << "demtrack sim: " << o.motion << ": " << error << '\n';
    return nullptr;
  }
  sim::BvhError be;
  const auto file = sim::parse_bvh(*text, be);
  if (!file) {
    err << "demtrack sim: " << o.motion << ": " << be.to_string() << '\n';
    return nullptr;
  }
  sim::BvhAutoMap mapping;
  if (o.joint_map.empty()) {
    mapping = sim::auto_joint_map(*file);
  } else {
    const auto map_text = read_text_file(o.joint_map, kMaxSettingsFileBytes, error);
    if (!map_text) {
      err << "demtrack sim: " << o.joint_map << ": " << error << '\n';
      return nullptr;
    }
    auto map = sim::parse_joint_map(*map_text, be);
    if (!map) {
      err << "demtrack sim: " << o.joint_map << ": " << be.to_string() << '\n';
      return nullptr;
    }
    mapping.map = std::move(*map);
    for (const sim::BvhJoint& j : file->joints) {
      if (!mapping.map.contains(j.name)) mapping.unmapped.push_back(j.name);
    }
  }
  sim::BvhImportOptions io;
  io.metres_per_unit = o.bvh_scale;
  io.up_axis = o.bvh_up;
  io.start_at_origin = true;
  io.name = std::filesystem::path(o.motion).stem().string();
  std::shared_ptr<const sim::BvhMotion> clip =
      sim::BvhMotion::create(*file, mapping.map, s, io, error);
  if (!clip) {
    err << "demtrack sim: " << o.motion << ": " << error << '\n';
    return nullptr;
  }
  // Our joints in skeleton order, each with the BVH joint driving it.
  std::vector<std::string> mapped;
  for (std::size_t j = 0; j < skel::kJointCount; ++j) {
    for (const auto& [name, ours] : mapping.map) {
      if (ours == j) mapped.push_back(std::string(skel::joint_name(ours)) + "=" + name);
    }
  }
  std::ostringstream seconds;
  seconds << std::fixed << std::setprecision(2) << clip->duration();
  out << "demtrack sim: " << o.motion << ": " << file->frames << " frames at "
      << std::lround(1.0 / file->frame_time) << " fps (" << seconds.str()
      << " s), 1 unit = " << clip->metres_per_unit() << " m"
      << (o.bvh_scale ? "" : " (from the hips height)") << ", up " << clip->up_axis()
      << (o.bvh_up ? "" : " (from the spine's direction)") << '\n'
      << "  mapped " << mapped.size() << ": " << join(mapped) << '\n';
  if (!mapping.unmapped.empty())
    out << "  unmapped " << mapping.unmapped.size() << ": " << join(mapping.unmapped) << '\n';
  const auto& f = clip->drives_fingers();
  out << "  fingers: "
      << (f[0] && f[1]   ? "from the clip"
          : f[0] || f[1] ? std::string("from the clip on the ") + (f[0] ? "left" : "right") +
                               ", the glove's scripted motion on the other hand"
                         : "the glove's scripted motion (the clip has none)")
      << '\n';
  return clip;
}

}  // namespace

fusion::Frame truth_frame(const sim::TruthFrame& truth, const skel::Skeleton& skeleton,
                          std::int64_t t_ns) {
  fusion::Frame f;
  f.t_ns = t_ns;
  for (std::size_t j = 0; j < skel::kJointCount; ++j) {
    const sim::JointTruth& jt = truth.joints[j];
    fusion::JointState& s = f.joints[j];
    const auto index = static_cast<skel::JointIndex>(j);
    s.local = dem::from_rotation_translation(jt.local, skeleton.info(index).rest_offset);
    s.pose = dem::log(s.local);
    s.twist.ang = jt.omega_local;
    s.twist.lin = Eigen::Vector3d::Zero();
    s.rates =
        dem::Dem{dem::left_jacobian_inv(s.pose.rot) * jt.omega_local, Eigen::Vector3d::Zero()};
    s.world = jt.world;
    s.angular_velocity_world = jt.omega_world;
    s.velocity_world = jt.velocity;
    s.flags.orientation_valid = s.flags.orientation_tracked = true;
    s.flags.angular_velocity_valid = s.flags.linear_velocity_valid = true;
    s.flags.source = fusion::PoseSource::exact;
  }
  return f;
}

int run_sim_command(const SimCommandOptions& o, std::ostream& out, std::ostream& err) {
  if (o.output.empty()) {
    err << "demtrack sim: -o OUT.mcap is required\n";
    return 1;
  }
  if (o.duration_s &&
      (!(*o.duration_s > 0) || !std::isfinite(*o.duration_s) || *o.duration_s > 24 * 3600)) {
    err << "demtrack sim: --duration must be in (0, 86400] s\n";
    return 1;
  }
  if (o.bvh_scale && (!(*o.bvh_scale > 0) || !std::isfinite(*o.bvh_scale))) {
    err << "demtrack sim: --bvh-scale must be a positive number of metres per unit\n";
    return 1;
  }
  if (o.bvh_up && !sim::named_bvh_up(*o.bvh_up)) {
    err << "demtrack sim: --bvh-up must be y or z (optionally signed: +z, -y)\n";
    return 1;
  }
  if (o.motion.empty() && (o.bvh_scale || o.bvh_up || !o.joint_map.empty())) {
    err << "demtrack sim: --bvh-scale, --bvh-up and --joint-map need --motion\n";
    return 1;
  }
  if (!(o.rate_hz >= 1 && o.rate_hz <= 1000)) {
    err << "demtrack sim: --rate must be 1 … 1000 Hz\n";
    return 1;
  }
  const auto plan = fusion::CalibrationPlan::named(o.plan);
  if (!plan || o.plan.find('+') != std::string::npos) {
    err << "demtrack sim: --plan '" << o.plan << "': expected standard, two-pose or full\n";
    return 1;
  }
  DaemonConfig config;  // the documented defaults: the standard station
  if (o.calibration) config.simulation.trainee.calibration = *plan;
  config.simulation.trainee.seed = o.seed;
  config.simulation.trainee.session_s = std::max(1.0, o.duration_s.value_or(10));
  config.simulation.auto_calibrate = o.calibration;
  config.fusion.output_rate_hz = o.rate_hz;
  sim::TraineeConfig tc = resolve_trainee(config, kStartNs);
  std::shared_ptr<const sim::BvhMotion> clip;
  if (!o.motion.empty()) {
    if (auto e = skel::validate(tc.body)) {
      err << "demtrack sim: body: " << *e << '\n';
      return 1;
    }
    clip = load_clip(o, skel::Skeleton::from_measurements(tc.body), out, err);
    if (!clip) return 1;
    tc.clip = clip;
    tc.clip_drives_fingers = clip->drives_fingers();
    tc.session_s = std::max(1.0, clip->duration());
  }
  std::unique_ptr<sim::SimulatedTrainee> trainee;
  try {
    trainee = std::make_unique<sim::SimulatedTrainee>(tc);
  } catch (const std::exception& e) {
    err << "demtrack sim: " << e.what() << '\n';
    return 1;
  }
  std::string error;
  std::optional<PipelineConfig> pc = pipeline_config_for(*trainee, config, error);
  if (!pc) {
    err << "demtrack sim: " << error << '\n';
    return 1;
  }
  pc->output_period_ns = period_for(o.rate_hz);
  auto pipeline = Pipeline::create(*pc, error);
  if (!pipeline) {
    err << "demtrack sim: " << error << '\n';
    return 1;
  }
  std::map<std::string, std::string> attached;
  for (const auto& d : trainee->devices()) {
    attached[d.slot] = d.device_id;
    if (auto why = pipeline->attach(d.slot, d.device_id)) {
      err << "demtrack sim: " << *why << '\n';
      return 1;
    }
  }
  RecordingOptions ro;
  ro.path = o.output;
  ro.chunk_age_on_record_time = true;  // same seed, same bytes, on any machine at any load
  ro.replace_existing = true;          // generated again from its seed, nothing recorded is lost
  // Simulated time kStartNs is the wall clock's now (or the given start).
  ro.clock =
      mcap::ClockMapping{kStartNs, o.wall_clock_ns.value_or(mcap::ClockMapping::now().realtime_ns)};
  auto recording = RecordingSink::open(ro, trainee->skeleton(), error);
  if (!recording || !recording->write_header(*pc, attached, {}, {}, kStartNs, error)) {
    err << "demtrack sim: " << o.output << ": " << error << '\n';
    return 1;
  }
  pipeline->set_sample_observer(recording.get());
  double end_s = o.duration_s.value_or(10);
  if (clip && !o.duration_s) {
    // To the end of the clip's first performance: after a prelude the
    // trainee holds still for clip_blend_s and the clip fades in over that
    // whole hold (Session::add's overlap; a performance lasts at least two
    // fades), so it starts where the prelude ends; it lasts the clip and
    // its ease-in and ease-out (the hold of its last pose after that is for
    // looping).
    end_s = std::max(
        0.1, sim::ClipPlayback(clip, tc.clip_blend_s, Eigen::Vector3d::Zero()).playback_end());
  }
  if (tc.calibration) {
    pipeline->start_calibration(*tc.calibration, kStartNs);
    if (const auto message = sim::calibration_event_message(*tc.calibration))
      recording->event(kStartNs, mcap::EventKind::state, std::string(sim::kCalibrationEventSource),
                       *message);
    end_s += tc.calibration->duration_s();
  }
  const std::int64_t end_ns = kStartNs + static_cast<std::int64_t>(std::llround(end_s * 1e9));
  std::uint64_t frames = 0, packets = 0;
  const auto on_frame = [&](const fusion::Frame& f) {
    recording->frame(std::make_shared<const fusion::Frame>(f));
    recording->ground_truth(to_frame_record(
        truth_frame(trainee->truth(f.t_ns), trainee->skeleton(), f.t_ns), trainee->skeleton()));
    ++frames;
  };
  std::vector<Packet> batch;
  ProgressBar bar(err, "demtrack sim", stderr_is_terminal());
  const InterruptRequest interrupt;
  const auto simulated = [&](std::int64_t t) {
    return seconds_of(t - kStartNs) + " / " + seconds_of(end_ns - kStartNs) + " simulated, " +
           std::to_string(frames) + " frames";
  };
  std::int64_t reached = kStartNs;
  for (std::int64_t t = kStartNs; t <= end_ns; t += kStepNs) {
    if (InterruptRequest::requested()) break;
    reached = t;
    bar.update(static_cast<double>(t - kStartNs) / static_cast<double>(end_ns - kStartNs),
               simulated(t));
    // Offline: wait for the writer rather than let the bounded queue drop.
    while (recording->backlog() > recording->capacity() / 2) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    batch.clear();
    trainee->advance(t, batch);
    for (const Packet& p : batch) {
      recording->packet(p);
      pipeline->push(p, on_frame);
      ++packets;
    }
  }
  // No final advance_to(): replay emits the ticks before its last packet
  // only, and the recorded /frames must be exactly what replay gives.
  const bool interrupted = InterruptRequest::requested();
  bar.finish(static_cast<double>(reached - kStartNs) / static_cast<double>(end_ns - kStartNs),
             simulated(reached));
  recording->close();  // a finished, valid file also when interrupted
  const RecordingStatus st = recording->status();
  if (!st.error.empty()) {
    err << "demtrack sim: " << o.output << ": " << st.error << '\n';
    return 1;
  }
  out << "demtrack sim: " << packets << " packets, " << frames << " frames ("
      << (interrupted ? seconds_of(reached - kStartNs) + " of " : std::string()) << end_s
      << " s simulated, seed " << o.seed << ") to " << o.output << ": " << st.messages
      << " messages, " << st.bytes << " bytes\n";
  if (st.dropped > 0) out << "  " << st.dropped << " records dropped by the recording queue\n";
  if (interrupted) {
    err << "demtrack sim: interrupted (signal " << InterruptRequest::signal_number()
        << "); the file holds the session up to then\n";
    return kExitInterrupted;
  }
  return 0;
}

void add_sim_command(CLI::App& app, int& exit_code) {
  auto opts = std::make_shared<SimCommandOptions>();
  CLI::App* cmd = app.add_subcommand(
      "sim",
      "Record a simulated trainee (standard station) with ground truth, as fast as possible");
  cmd->add_option("-o,--output", opts->output, "the .mcap file to write")->required();
  cmd->add_option("--seed", opts->seed, "simulation seed (same seed and --wall-clock, same bytes)");
  cmd->add_option("--wall-clock", opts->wall_clock_ns,
                  "CLOCK_REALTIME ns the simulated session starts at, for the log times "
                  "(default: now)")
      ->check(CLI::Range(std::int64_t{0}, std::int64_t{4'000'000'000'000'000'000}));
  cmd->add_option_function<double>(
      "--duration", [opts](double v) { opts->duration_s = v; },
      "seconds of session after the calibration (default 10, with --motion the clip's length; "
      "longer loops the clip)");
  cmd->add_option("--rate", opts->rate_hz, "output frames per second (1 … 1000)");
  cmd->add_flag("!--no-calibration", opts->calibration, "skip the calibration plan");
  cmd->add_option(
      "--plan", opts->plan,
      "the calibration plan performed first: full (default, 25.8 s), two-pose or standard");
  cmd->add_option("--motion", opts->motion,
                  "perform this BVH clip after the calibration instead of the scripted motions");
  cmd->add_option_function<double>(
      "--bvh-scale", [opts](double v) { opts->bvh_scale = v; },
      "metres per BVH unit (default: the clip's hips height scaled to the body's)");
  cmd->add_option_function<std::string>(
      "--bvh-up", [opts](const std::string& v) { opts->bvh_up = v; },
      "the BVH's up axis, y or z (default: the one the clip's spine points along)");
  cmd->add_option("--joint-map", opts->joint_map,
                  "'bvh_joint = our_joint' lines replacing the automatic joint mapping");
  cmd->footer(
      "Progress on stderr when it is a terminal.\n"
      "Exit codes: 0 written; 1 bad arguments, an unreadable or malformed BVH or joint map (the "
      "message names the line), or the file could not be written; 130 interrupted (Ctrl-C or "
      "SIGTERM): the file is finished with the session up to then and the summary says how "
      "far it got.");
  cmd->callback([opts, &exit_code] { exit_code = run_sim_command(*opts, std::cout, std::cerr); });
}

}  // namespace demtrack::daemon
