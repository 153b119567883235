// The control socket (daemon/status/control_server.hpp) wired to
// demtrackd's station: "calibrate <plan>" starts the plan through the
// calibration gate the live page's buttons use too (one at a time),
// "calibration" answers the fuser's calibration as the calibration file's
// text once a plan is done (for `demtrack calibrate` to write).
#pragma once

#include <memory>
#include <string>
#include <string_view>

#include "daemon/status/control_server.hpp"

namespace demtrack::daemon {

class CalibrationGate;
class Station;
struct DaemonConfig;

/// The answer to one control request (the protocol in control_server.hpp).
std::string answer_control_request(std::string_view request, const DaemonConfig& config,
                                   Station& station, CalibrationGate& gate);

/// Serves control requests for `station` at `path`. nullptr with `error`
/// when it cannot listen (the daemon runs on without control).
std::unique_ptr<ControlServer> start_station_control(const DaemonConfig& config, Station& station,
                                                     const std::shared_ptr<CalibrationGate>& gate,
                                                     const std::string& path, std::string& error);

}  // namespace demtrack::daemon
