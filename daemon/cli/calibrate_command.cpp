#include "daemon/cli/calibrate_command.hpp"

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <iostream>
#include <memory>
#include <optional>
#include <thread>

#include "daemon/cli/calibration_prompt.hpp"
#include "daemon/cli/record_command.hpp"
#include "daemon/cli/remote_calibration.hpp"
#include "daemon/cli/run_command.hpp"
#include "daemon/process/logging.hpp"
#include "daemon/process/signals.hpp"
#include "daemon/station/station.hpp"
#include "devices/pipeline/calibration_file.hpp"
#include "drivers/transport.hpp"

namespace demtrack::daemon {

namespace {

constexpr std::int64_t kPollNs = 50'000'000;  // prompt refresh (real time) / virtual step
/// Past the plan's end, how long to wait for the tick that finishes it
/// (the output clock lags by the silent latency; a stalled station must
/// not hang the command).
constexpr std::int64_t kFinishGraceNs = 2'000'000'000;

struct Progress {
  bool started = false;  // the procedure is the one we started
  std::size_t step = 0;
  double progress = 0;
  fusion::CalibrationStatus status = fusion::CalibrationStatus::running;
  std::vector<std::string> messages;
  std::vector<std::string> notes;  // not failures (CalibrationProcedure::notes)
};

Progress read_progress(Station& station, std::int64_t plan_start, std::int64_t now) {
  Progress p;
  station.with_pipeline([&](Pipeline& pipeline) {
    const fusion::CalibrationProcedure* c = pipeline.calibration();
    if (c == nullptr || (plan_start != 0 && c->start_ns() != plan_start)) return;
    p.started = true;
    p.step = c->step();
    p.progress = c->step_progress(now);
    p.status = c->status();
    p.messages = c->messages();
    p.notes = c->notes();
  });
  return p;
}

std::string glove_names(const UserCalibration& c) {
  std::string s;
  for (std::size_t side = 0; side < 2; ++side) {
    if (!c.gloves[side]) continue;
    if (!s.empty()) s += ", ";
    s += side == 0 ? "left" : "right";
  }
  return s.empty() ? "none" : s;
}

}  // namespace

int run_calibrate_command(const CalibrateCommandOptions& o, std::ostream& out, std::ostream& err) {
  const std::string me = "demtrack calibrate";
  if (!(o.lead_in_s >= 0) || !std::isfinite(o.lead_in_s)) {
    err << me << ": the lead-in must be ≥ 0 s\n";
    return kExitConfigError;
  }
  if (auto why = setup_logging(o.log_level)) {
    err << me << ": " << *why << "\n";
    return kExitConfigError;
  }
  SignalWatcher signals;  // before any thread: SIGINT aborts, nothing is written
  if (!signals.ok()) {
    err << me << ": cannot set up signal handling\n";
    return kExitRuntimeError;
  }
  std::optional<DaemonConfig> config = load_command_config(o.config_file, me, err);
  if (!config) return kExitConfigError;
  const std::string output =
      !o.output.empty() ? o.output : config->user.calibration_file.value_or(std::string());
  if (output.empty()) {
    err << me << ": no calibration file to write: set user.calibration in " << config->file
        << " or pass --output CAL.toml\n";
    return kExitConfigError;
  }

  const auto named = fusion::CalibrationPlan::named(o.plan + (o.functional ? "+functional" : ""));
  if (!named || o.plan.ends_with("+functional")) {
    err << me << ": --plan '" << o.plan << "': expected standard, two-pose or full\n";
    return kExitConfigError;
  }
  const fusion::CalibrationPlan& plan = *named;
  // Beside a running demtrackd (which holds the devices) the plan runs there.
  if (!o.standalone && !o.virtual_clock) {
    if (const auto socket = running_daemon_status_socket(
            !o.socket.empty() ? o.socket : config->status.socket_path)) {
      RemoteCalibration r;
      r.status_socket = *socket;
      r.plan_name = o.plan + (o.functional ? "+functional" : "");
      r.plan = plan;
      r.output = output;
      r.terminal = o.terminal;
      return run_remote_calibration(r, signals, out, err);
    }
  }
  const bool simulated = config->source == SourceKind::simulated;
  if (simulated) {
    // The trainee performs exactly this plan from the station's start.
    config->simulation.auto_calibrate = true;
    config->simulation.trainee.calibration = plan;
  }
  StationOptions so;
  so.virtual_clock = o.virtual_clock;
  so.config_outputs = false;
  so.config_recording = false;
  std::string error;
  auto station = Station::create(*config, so, error);
  if (!station) {
    err << me << ": " << config->file << ": " << error << "\n";
    return kExitConfigError;
  }
  if (o.prepare) o.prepare(*station);
  if (!station->start(error)) {
    err << me << ": " << error << "\n";
    return kExitRuntimeError;
  }
  CalibrationPrompt prompt(plan, out, o.terminal);
  out << me << ": " << plan.steps.size() << " steps, " << plan.duration_s() << " s"
      << (simulated ? " (the simulated trainee performs them)" : "") << "\n";

  // The clock the plan runs in: virtual time advances only here.
  auto advance = [&](std::int64_t until) {
    if (o.virtual_clock) {
      station->run_until(until);
      return true;
    }
    return signals.wait(std::chrono::milliseconds(std::max<std::int64_t>(
               1, (until - station->now_ns()) / 1'000'000))) != SignalRequest::stop;
  };

  std::int64_t plan_start = 0;
  if (simulated) {
    // Replaces the station's own start-of-session plan with ours at the
    // same instant, so the procedure's windows match the trainee's poses.
    plan_start = station->start_ns();
    station->with_pipeline([&](Pipeline& p) { p.start_calibration(plan, plan_start); });
  } else {
    const std::int64_t go = station->now_ns() + std::llround(o.lead_in_s * 1e9);
    for (std::int64_t now = station->now_ns(); now < go; now = station->now_ns()) {
      prompt.lead_in(static_cast<double>(go - now) * 1e-9);
      if (!advance(std::min(go, now + kPollNs))) {
        station->stop();
        err << "\n" << me << ": interrupted, no file written\n";
        return kExitRuntimeError;
      }
    }
    station->start_calibration(plan);  // starts at the pipeline's next pass
  }

  const auto plan_ns = static_cast<std::int64_t>(std::llround(plan.duration_s() * 1e9));
  std::int64_t deadline = station->now_ns() + plan_ns + kFinishGraceNs;
  Progress p;
  for (;;) {
    const std::int64_t now = station->now_ns();
    p = read_progress(*station, plan_start, now);
    if (p.started && plan_start == 0) {
      // Live: learn when the plan really started, for the deadline.
      station->with_pipeline([&](Pipeline& pl) { plan_start = pl.calibration()->start_ns(); });
      deadline = plan_start + plan_ns + kFinishGraceNs;
    }
    if (p.started) prompt.update(p.step, p.progress, p.messages);
    if (p.started && p.status != fusion::CalibrationStatus::running) break;
    if (now >= deadline) {
      station->stop();
      err << me
          << ": the calibration did not finish (no frames from the pipeline?), no file "
             "written\n";
      return kExitRuntimeError;
    }
    if (!advance(now + kPollNs)) {
      station->stop();
      err << "\n" << me << ": interrupted, no file written\n";
      return kExitRuntimeError;
    }
  }

  UserCalibration captured;
  station->with_pipeline(
      [&](Pipeline& pl) { captured = capture_calibration(pl.fuser(), config->user.name); });
  station->stop();

  std::vector<std::string> problems = p.messages;
  for (const UserCalibration::Imu& imu : captured.imus) {
    if (!imu.calibration.calibrated) problems.push_back(imu.slot + ": not calibrated");
  }
  if (p.status == fusion::CalibrationStatus::failed || !problems.empty()) {
    err << me << ": calibration failed";
    for (const std::string& m : problems) err << "\n  " << m;
    err << "\n" << me << ": no file written\n";
    return kExitRuntimeError;
  }
  if (auto why = save_calibration(captured, output)) {
    err << me << ": " << *why << "\n";
    return kExitRuntimeError;
  }
  for (const std::string& n : p.notes) out << me << ": note: " << n << "\n";
  out << me << ": wrote " << output << " (" << captured.imus.size()
      << " IMUs, gloves: " << glove_names(captured) << ")\n";
  return kExitOk;
}

void add_calibrate_command(CLI::App& app, int& exit_code) {
  auto opts = std::make_shared<CalibrateCommandOptions>();
  CLI::App* cmd = app.add_subcommand(
      "calibrate",
      "Guided calibration: hold the poses shown, then the user's calibration file is "
      "written");
  cmd->add_option("-c,--config", opts->config_file, kConfigOptionHelp);
  cmd->add_option(
      "--plan", opts->plan,
      "full (default, 25.8 s: stand still, magnetometer rotations for gyro bias and hard "
      "iron, T-pose, N-pose, hand poses), two-pose (T-pose, N-pose, hand poses: arm mountings "
      "about the vertical) or standard (N-pose, hand poses)");
  cmd->add_flag("--functional", opts->functional,
                "also the functional step: flex and extend both elbows (refines the forearm IMUs)");
  cmd->add_option("--output", opts->output,
                  "calibration file to write (default: user.calibration of the configuration)");
  cmd->add_option("--lead-in", opts->lead_in_s, "live devices: seconds to get ready (default 3)");
  cmd->add_option("--socket", opts->socket,
                  "a running demtrackd's status socket (default: the configuration's [status] "
                  "socket, then where `demtrack status` looks)");
  cmd->add_flag("--standalone", opts->standalone,
                "open the devices here even when a demtrackd runs (it must not hold them)");
  cmd->add_option("--log-level", opts->log_level,
                  "trace, debug, info, warn (default), error, critical, off");
  cmd->footer(
      "When a demtrackd runs, the plan runs on it (its outputs keep streaming) and this "
      "command shows the steps and writes the result; else it opens the devices itself.\n"
      "With the simulated source the trainee performs the plan itself.\nExit codes: 0 written; "
      "1 bad arguments or configuration error; 2 a step failed, interrupted or the file could "
      "not be written (then nothing is written).");
  cmd->callback([opts, &exit_code] {
    opts->terminal = ::isatty(STDOUT_FILENO) != 0;
    exit_code = run_calibrate_command(*opts, std::cout, std::cerr);
  });
}

}  // namespace demtrack::daemon
