#include "daemon/cli/run_command.hpp"

#include <spdlog/spdlog.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <iostream>
#include <memory>

#include "daemon/cli/control_wiring.hpp"
#include "daemon/cli/view_wiring.hpp"
#include "daemon/config/config_loader.hpp"
#include "daemon/process/logging.hpp"
#include "daemon/process/service_notify.hpp"
#include "daemon/process/signals.hpp"
#include "daemon/process/terminal_panel.hpp"
#include "daemon/station/calibration_gate.hpp"
#include "daemon/station/station.hpp"
#include "daemon/status/status_json.hpp"
#include "daemon/status/status_server.hpp"
#include "daemon/status/status_view.hpp"
#include "devices/install_location.hpp"
#include "drivers/transport.hpp"

namespace demtrack::daemon {

namespace {
constexpr std::int64_t kNotifyPeriodNs = 1'000'000'000;  // STATUS= at most once a second
}  // namespace

std::string default_config_path() {
  // Read while the program starts, before any thread that could setenv().
  // NOLINTNEXTLINE(concurrency-mt-unsafe)
  if (const char* env = std::getenv("DEMTRACK_CONFIG"); env != nullptr && *env != '\0') return env;
  if (const auto prefix = installed_prefix()) {
    return installed_config_dir(*prefix) + "/demtrackd.toml";
  }
  if (const auto tree = build_source_tree()) return *tree + "/daemon/config/demtrackd.toml";
  return kSystemConfigPath;
}

int run_daemon(const RunOptions& options, std::ostream& err) {
  if (auto why = setup_logging(options.log_level)) {
    err << "demtrackd: " << *why << "\n";
    return kExitConfigError;
  }
  // Before any thread exists, so every thread inherits the blocked mask.
  SignalWatcher signals;
  if (!signals.ok()) {
    err << "demtrackd: cannot set up signal handling\n";
    return kExitRuntimeError;
  }
  const std::string path =
      options.config_file.empty() ? default_config_path() : options.config_file;
  ConfigLoadResult loaded = load_config(path);
  if (!loaded.config) {
    for (const auto& e : loaded.errors) err << e.to_string() << "\n";
    err << "demtrackd: " << loaded.errors.size() << " error(s) in " << path << "\n";
    return kExitConfigError;
  }
  DaemonConfig config = std::move(*loaded.config);
  config.file = path;

  // The view on a terminal: log lines on the same terminal go through its
  // panel, printed above the view instead of under its next redraw. Set up
  // before the station's threads log anything.
  const bool view = options.status_view && config.status.terminal && isatty(STDOUT_FILENO) == 1;
  std::shared_ptr<TerminalPanel> panel;
  if (view) {
    panel = std::make_shared<TerminalPanel>(STDOUT_FILENO, STDERR_FILENO);
    if (isatty(STDERR_FILENO) == 1) (void)setup_logging(options.log_level, panel);
  }

  // A second daemon with the same status socket would stream to the same
  // outputs and devices: refuse before opening anything.
  const std::string socket_path =
      config.status.socket_path.empty() ? default_status_socket_path() : config.status.socket_path;
  if (StatusServer::served(socket_path)) {
    err << "demtrackd: another demtrackd is already running: it serves status at " << socket_path
        << " and streams to the same outputs. Stop it first (`sudo systemctl stop demtrackd`, "
           "or Ctrl-C where it runs; `demtrack status` shows it), or give this one its own "
           "[status] socket and output ports in "
        << path << "\n";
    return kExitRuntimeError;
  }

  std::string error;
  StationOptions station_options;
  station_options.realtime_priority = options.realtime_priority;
  // Under systemd's watchdog the pipeline thread itself pings.
  station_options.watchdog_period_ns = watchdog_ping_period_ns();
  station_options.watchdog_ping = notify_watchdog;
  auto station = Station::create(config, station_options, error);
  if (!station) {
    err << "demtrackd: " << path << ": " << error << "\n";
    return kExitConfigError;
  }
  // Before start(): the view observes the station's frames.
  auto gate = std::make_shared<CalibrationGate>(*station);
  auto web_view = start_station_view(config, *station, gate, error);
  if (!web_view && !error.empty()) {
    spdlog::warn("{} (the live view is off; tracking and outputs go on)", error);
  }
  if (!station->start(error)) {
    err << "demtrackd: " << error << "\n";
    return kExitRuntimeError;
  }
  spdlog::info("demtrackd running: {} source, config {}", to_string(config.source), path);

  if (web_view) spdlog::info("live view at {}", web_view->url());
  auto server = StatusServer::start(socket_path, error);
  if (!server) {
    spdlog::warn("status socket {}: {} (status not served)", socket_path, error);
  } else {
    spdlog::info("status at {}", socket_path);
  }
  // Beside the status: `demtrack calibrate` runs the plan on this station.
  auto control =
      start_station_control(config, *station, gate, control_socket_path(socket_path), error);
  if (!control) spdlog::warn("{} (demtrack calibrate cannot reach this daemon)", error);
  const auto view_period = std::chrono::milliseconds(
      config.status.terminal_rate_hz > 0 ? static_cast<int>(1000.0 / config.status.terminal_rate_hz)
                                         : 250);
  notify_ready(status_summary(station->status()));
  if (station_options.watchdog_period_ns > 0) {
    spdlog::info("watchdog: the pipeline thread pings every {} ms",
                 station_options.watchdog_period_ns / 1'000'000);
  }
  std::int64_t next_notify_ns = 0;
  const std::int64_t deadline =
      options.duration_s > 0
          ? drivers::monotonic_ns() + static_cast<std::int64_t>(options.duration_s * 1e9)
          : 0;
  int code = kExitOk;
  for (;;) {
    const SignalRequest req = signals.wait(view_period);
    if (req == SignalRequest::stop) {
      spdlog::info("signal {}: stopping", signals.last_signal());
      break;
    }
    if (req == SignalRequest::reload) {
      spdlog::info("SIGHUP: reloading {}", path);
      ConfigLoadResult again = load_config(path);
      if (!again.config) {
        for (const auto& e : again.errors) spdlog::error("reload: {}", e.to_string());
        spdlog::error("reload: keeping the running configuration");
      } else {
        again.config->file = path;
        if (!station->reload(*again.config, error)) spdlog::error("reload: {}", error);
      }
    }
    StationStatus status = station->status();
    if (web_view) {
      for (auto& o : web_view->status()) status.outputs.push_back(std::move(o));
      web_view->publish_status(to_json(status));
    }
    if (server) server->publish(to_json(status));
    if (const std::int64_t now = drivers::monotonic_ns(); now >= next_notify_ns) {
      notify_status(status_summary(status));
      next_notify_ns = now + kNotifyPeriodNs;
    }
    if (view) {
      // The terminal's size now (it may have been resized): the view fits
      // it, one row left for the cursor, so its header never scrolls away.
      winsize ws{};
      const bool sized = ::ioctl(STDOUT_FILENO, TIOCGWINSZ, &ws) == 0 && ws.ws_col > 0;
      const std::size_t width = sized ? ws.ws_col : 80;
      const std::size_t height = sized && ws.ws_row > 1 ? ws.ws_row - 1U : 0;
      panel->draw(render_status(status, width, height));
    }
    if (deadline != 0 && drivers::monotonic_ns() >= deadline) break;
  }
  notify_stopping();
  if (control) control->stop();  // its requests use the station
  station->stop();               // before the view: the pipeline thread feeds it
  if (web_view) web_view->stop();
  if (server) server->stop();
  const StationStatus final_status = station->status();
  spdlog::info("demtrackd stopped: {} frames", final_status.frames);
  return code;
}

}  // namespace demtrack::daemon
