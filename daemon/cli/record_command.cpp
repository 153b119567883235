#include "daemon/cli/record_command.hpp"

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>

#include "daemon/cli/run_command.hpp"
#include "daemon/cli/sim_command.hpp"
#include "daemon/config/config_loader.hpp"
#include "daemon/process/logging.hpp"
#include "daemon/process/signals.hpp"
#include "daemon/station/recording_sink.hpp"
#include "daemon/station/sim_source.hpp"
#include "daemon/station/station.hpp"
#include "drivers/transport.hpp"

namespace demtrack::daemon {

namespace {

constexpr auto kTick = std::chrono::milliseconds(100);  // signal wait = progress granularity
constexpr std::int64_t kPlainProgressNs = 1'000'000'000;

std::string seconds_text(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f s", s);
  return buf;
}

}  // namespace

std::optional<DaemonConfig> load_command_config(const std::string& path_in,
                                                const std::string& command, std::ostream& err) {
  const std::string path = path_in.empty() ? default_config_path() : path_in;
  ConfigLoadResult loaded = load_config(path);
  if (!loaded.config) {
    for (const auto& e : loaded.errors) err << e.to_string() << "\n";
    err << command << ": " << loaded.errors.size() << " error(s) in " << path << "\n";
    return std::nullopt;
  }
  loaded.config->file = path;
  return std::move(loaded.config);
}

int run_record_command(const RecordCommandOptions& o, std::ostream& out, std::ostream& err) {
  const std::string me = "demtrack record";
  if (o.output.empty()) {
    err << me << ": -o OUT.mcap is required\n";
    return kExitConfigError;
  }
  if (!(o.duration_s >= 0) || !std::isfinite(o.duration_s)) {
    err << me << ": --duration must be ≥ 0 s (0 = until SIGINT/SIGTERM)\n";
    return kExitConfigError;
  }
  if (auto why = setup_logging(o.log_level)) {
    err << me << ": " << *why << "\n";
    return kExitConfigError;
  }
  // Before the station's threads exist, so they all inherit the mask.
  SignalWatcher signals;
  if (!signals.ok()) {
    err << me << ": cannot set up signal handling\n";
    return kExitRuntimeError;
  }
  std::optional<DaemonConfig> config = load_command_config(o.config_file, me, err);
  if (!config) return kExitConfigError;

  std::string error;
  auto station = Station::create(*config, StationOptions{}, error);
  if (!station) {
    err << me << ": " << config->file << ": " << error << "\n";
    return kExitConfigError;
  }
  RecordingOptions ro;
  ro.path = o.output;
  ro.compression = config->recording.compression;
  ro.record_samples = config->recording.record_samples;
  ro.record_frames = config->recording.record_frames;
  auto recording = RecordingSink::open(ro, station->skeleton(), error);
  if (!recording) {
    err << me << ": " << error << "\n";
    return kExitRuntimeError;
  }
  RecordingSink* rec = recording.get();
  station->set_recording(std::move(recording));
  if (SimSource* sim = station->sim_source()) {
    // The simulator knows what really happened: record it next to the
    // frames (/ground_truth), as `demtrack sim` does, for grading.
    const skel::Skeleton skeleton = station->skeleton();
    station->set_frame_observer([sim, rec, skeleton](const fusion::Frame& f) {
      const sim::TruthFrame truth =
          sim->with_trainee([&](sim::SimulatedTrainee& t) { return t.truth(f.t_ns); });
      rec->ground_truth(to_frame_record(truth_frame(truth, skeleton, f.t_ns), skeleton));
    });
  }
  if (!station->start(error)) {
    err << me << ": " << error << "\n";
    return kExitRuntimeError;
  }
  const std::int64_t t0 = station->start_ns();
  // Scripts (and the crash test) read this line to know the file is live.
  out << me << ": recording " << rec->path() << " from t=" << t0 << " ns ("
      << (o.duration_s > 0 ? seconds_text(o.duration_s) : std::string("until SIGINT/SIGTERM"))
      << ")" << std::endl;

  // From now, not from t0: building the station (the trainee's motion)
  // takes a while on a loaded machine and is not recording time.
  const std::int64_t deadline =
      o.duration_s > 0
          ? drivers::monotonic_ns() + static_cast<std::int64_t>(std::llround(o.duration_s * 1e9))
          : 0;
  std::int64_t next_plain = t0 + kPlainProgressNs;
  int code = kExitOk;
  for (;;) {
    const std::int64_t now = drivers::monotonic_ns();
    const std::int64_t left = deadline != 0 ? deadline - now : 0;
    const auto wait = deadline != 0 ? std::min<std::chrono::milliseconds>(
                                          kTick, std::chrono::milliseconds(left / 1'000'000 + 1))
                                    : kTick;
    if (deadline != 0 && left <= 0) break;
    if (signals.wait(wait) == SignalRequest::stop) break;  // SIGHUP: nothing to reload here
    const RecordingStatus st = rec->status();
    const std::int64_t t = drivers::monotonic_ns();
    if (!st.error.empty()) {
      err << me << ": " << rec->path() << ": recording stopped: " << st.error << "\n";
      code = kExitRuntimeError;
      break;
    }
    const std::string line = seconds_text(static_cast<double>(t - t0) * 1e-9) + ", " +
                             std::to_string(st.messages) + " messages, " +
                             std::to_string(st.bytes) + " bytes";
    if (o.progress == 1) {
      err << "\r" << me << ": " << line << "   " << std::flush;
    } else if (o.progress == 2 && t >= next_plain) {
      next_plain += kPlainProgressNs;
      out << me << ": " << line << " at t=" << t << " ns" << std::endl;
    }
  }
  const double recorded_s = static_cast<double>(drivers::monotonic_ns() - t0) * 1e-9;
  station->stop();  // drains the pipeline, closes the recording
  if (o.progress == 1) err << "\n";
  const RecordingStatus st = rec->status();
  if (!st.error.empty() && code == kExitOk) {
    err << me << ": " << rec->path() << ": " << st.error << "\n";
    code = kExitRuntimeError;
  }
  out << me << ": " << rec->path() << ": " << st.messages << " messages, " << st.bytes << " bytes, "
      << seconds_text(recorded_s);
  if (st.dropped > 0) out << ", " << st.dropped << " records dropped";
  out << "\n";
  return code;
}

void add_record_command(CLI::App& app, int& exit_code) {
  auto opts = std::make_shared<RecordCommandOptions>();
  CLI::App* cmd = app.add_subcommand(
      "record", "Run the configured station in real time and record the session to an MCAP file");
  cmd->add_option("-c,--config", opts->config_file, kConfigOptionHelp);
  cmd->add_option("-o,--output", opts->output, "the .mcap file to write")->required();
  cmd->add_option("--duration", opts->duration_s,
                  "stop after S seconds (default 0: until SIGINT/SIGTERM)");
  cmd->add_option("--log-level", opts->log_level,
                  "trace, debug, info, warn (default), error, critical, off");
  cmd->add_flag("--progress", opts->plain_progress,
                "one progress line per second on stdout when stderr is not a terminal");
  cmd->footer(
      "Records raw packets, decoded samples, frames, /tf, /events and the configuration "
      "(attachments) while feeding the configured outputs; a simulated trainee's ground truth "
      "too.\nExit codes: 0 recorded; 1 bad arguments or configuration error; 2 runtime error "
      "(the file or an output cannot be opened, the recording failed).");
  cmd->callback([opts, &exit_code] {
    opts->progress = ::isatty(STDERR_FILENO) != 0 ? 1 : (opts->plain_progress ? 2 : 0);
    exit_code = run_record_command(*opts, std::cout, std::cerr);
  });
}

}  // namespace demtrack::daemon
