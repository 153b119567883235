// The live view (daemon/view/view_server.hpp) wired to what runs it:
// demtrackd's station (frames, status, the control buttons) or
// `demtrack replay` (frames only; no control).
#pragma once

#include <memory>
#include <string>

#include "daemon/view/view_options.hpp"
#include "daemon/view/view_server.hpp"
#include "fusion/skeleton.hpp"

namespace demtrack::daemon {

class CalibrationGate;
class Station;
struct DaemonConfig;

/// The page's folder: PREFIX/share/demtrack/view when installed, the source
/// tree's daemon/view/page from a build tree, "" when neither is found.
std::string default_view_page_dir();

/// Starts the view of a running station (before Station::start(): it sets
/// the station's frame observer); its buttons start plans through `gate`
/// (shared with the control socket: one calibration at a time). nullptr
/// and `error` when [view] is disabled (error empty) or it cannot listen
/// (the daemon runs without it).
std::unique_ptr<ViewServer> start_station_view(const DaemonConfig& config, Station& station,
                                               const std::shared_ptr<CalibrationGate>& gate,
                                               std::string& error);

/// The view of a replay: frames only, the buttons answer that a replay
/// cannot be calibrated.
std::unique_ptr<ViewServer> start_replay_view(ViewOptions options, const skel::Skeleton& skeleton,
                                              std::string& error);

}  // namespace demtrack::daemon
