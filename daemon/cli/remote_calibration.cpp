#include "daemon/cli/remote_calibration.hpp"

#include <chrono>
#include <cmath>
#include <ostream>

#include "daemon/cli/calibration_prompt.hpp"
#include "daemon/cli/run_command.hpp"
#include "daemon/process/signals.hpp"
#include "daemon/status/control_server.hpp"
#include "daemon/status/status_json.hpp"
#include "daemon/status/status_server.hpp"
#include "devices/pipeline/calibration_file.hpp"
#include "drivers/transport.hpp"

namespace demtrack::daemon {

namespace {

constexpr auto kPoll = std::chrono::milliseconds(100);
/// How long the plan may take to show as running in the daemon's status
/// (published a few times a second) before the command gives up.
constexpr std::int64_t kStartGraceNs = 5'000'000'000;
/// Past the plan's length, how long to wait for it to end.
constexpr std::int64_t kFinishGraceNs = 5'000'000'000;
constexpr std::string_view kOk = "ok";
constexpr std::string_view kRefused = "refused ";

}  // namespace

std::optional<std::string> running_daemon_status_socket(const std::string& configured) {
  std::vector<std::string> paths;
  if (!configured.empty()) {
    paths.push_back(configured);
  } else {
    paths = {default_status_socket_path()};
    for (const std::string& p : {system_status_socket_path(), user_fallback_status_socket_path()}) {
      if (p != paths[0]) paths.push_back(p);
    }
  }
  for (const std::string& p : paths) {
    if (StatusServer::served(p)) return p;
  }
  return std::nullopt;
}

int run_remote_calibration(const RemoteCalibration& r, SignalWatcher& signals, std::ostream& out,
                           std::ostream& err) {
  const std::string me = "demtrack calibrate";
  const std::string control = control_socket_path(r.status_socket);
  std::string error;
  const auto started = send_control_request(control, "calibrate " + r.plan_name, error);
  if (!started) {
    err << me << ": a demtrackd runs (status at " << r.status_socket << ") but " << error << "\n";
    return kExitRuntimeError;
  }
  if (*started != kOk) {
    const std::string why =
        started->starts_with(kRefused) ? started->substr(kRefused.size()) : *started;
    err << me << ": the running demtrackd refused: " << why << "\n";
    return kExitRuntimeError;
  }
  out << me << ": " << r.plan.steps.size() << " steps, " << r.plan.duration_s()
      << " s, on the running demtrackd (status at " << r.status_socket
      << "; its outputs keep streaming)\n";

  CalibrationPrompt prompt(r.plan, out, r.terminal);
  const auto plan_ns = static_cast<std::int64_t>(std::llround(r.plan.duration_s() * 1e9));
  std::int64_t deadline = drivers::monotonic_ns() + kStartGraceNs;
  bool running = false;
  CalibrationStatusView last;
  for (;;) {
    const auto doc = fetch_status(r.status_socket, error);
    const auto status = doc ? parse_status_json(*doc, error) : std::nullopt;
    if (!status) {
      err << "\n" << me << ": lost the daemon's status: " << error << "; no file written\n";
      return kExitRuntimeError;
    }
    last = status->calibration;
    if (last.state == "running") {
      if (!running) deadline = drivers::monotonic_ns() + plan_ns + kFinishGraceNs;
      running = true;
      const std::size_t step = last.step_number > 0 ? last.step_number - 1 : 0;
      prompt.update(step, last.progress, last.messages);
    } else if (running) {
      prompt.update(r.plan.steps.size(), 1.0, last.messages);
      break;
    }
    if (drivers::monotonic_ns() >= deadline) {
      err << "\n"
          << me << ": the plan " << (running ? "did not finish" : "did not start")
          << " in the running demtrackd; no file written\n";
      return kExitRuntimeError;
    }
    if (signals.wait(kPoll) == SignalRequest::stop) {
      err << "\n" << me << ": interrupted (the plan goes on in demtrackd), no file written\n";
      return kExitRuntimeError;
    }
  }

  std::vector<std::string> problems = last.messages;
  std::optional<UserCalibration> captured;
  if (last.state == "done") {
    const auto answer = send_control_request(control, "calibration", error);
    if (!answer) {
      problems.push_back("the result: " + error);
    } else if (!answer->starts_with("ok\n")) {
      problems.push_back("the result: " + *answer);
    } else {
      const CalibrationLoadResult parsed = parse_calibration(answer->substr(3), control);
      for (const auto& e : parsed.errors) problems.push_back("the result: " + e.to_string());
      captured = parsed.calibration;
    }
  }
  if (captured) {
    for (const UserCalibration::Imu& imu : captured->imus) {
      if (!imu.calibration.calibrated) problems.push_back(imu.slot + ": not calibrated");
    }
  }
  if (last.state != "done" || !captured || !problems.empty()) {
    err << me << ": calibration " << (last.state == "done" ? "incomplete" : last.state);
    for (const std::string& m : problems) err << "\n  " << m;
    err << "\n" << me << ": no file written\n";
    return kExitRuntimeError;
  }
  if (auto why = save_calibration(*captured, r.output)) {
    err << me << ": " << *why << "\n";
    return kExitRuntimeError;
  }
  out << me << ": wrote " << r.output << " (" << captured->imus.size() << " IMUs)\n";
  return kExitOk;
}

}  // namespace demtrack::daemon
