#include "daemon/cli/control_wiring.hpp"

#include "daemon/config/daemon_config.hpp"
#include "daemon/station/calibration_gate.hpp"
#include "daemon/station/station.hpp"
#include "devices/pipeline/calibration_file.hpp"

namespace demtrack::daemon {

std::string answer_control_request(std::string_view request, const DaemonConfig& config,
                                   Station& station, CalibrationGate& gate) {
  constexpr std::string_view kCalibrate = "calibrate ";
  if (request.starts_with(kCalibrate)) {
    const std::string name(request.substr(kCalibrate.size()));
    const auto plan = fusion::CalibrationPlan::named(name);
    if (!plan) {
      return "refused unknown plan '" + name +
             "': expected standard, two-pose or full (each may end in +functional)";
    }
    const std::string why = gate.start(*plan, "calibration");
    return why.empty() ? "ok" : "refused " + why;
  }
  if (request == "calibration") {
    const std::string state = station.status().calibration.state;
    if (state != "done") {
      return "refused no finished calibration to give (calibration state: " + state + ")";
    }
    UserCalibration captured;
    station.with_pipeline(
        [&](Pipeline& pl) { captured = capture_calibration(pl.fuser(), config.user.name); });
    captured.written = utc_timestamp_now();  // the file's text names when it was taken
    return "ok\n" + format_calibration(captured);
  }
  std::string shown(request.substr(0, 40));
  return "refused unknown request '" + shown + "': expected 'calibrate <plan>' or 'calibration'";
}

std::unique_ptr<ControlServer> start_station_control(const DaemonConfig& config, Station& station,
                                                     const std::shared_ptr<CalibrationGate>& gate,
                                                     const std::string& path, std::string& error) {
  return ControlServer::start(
      path,
      [&config, &station, gate](std::string_view request) {
        return answer_control_request(request, config, station, *gate);
      },
      error);
}

}  // namespace demtrack::daemon
