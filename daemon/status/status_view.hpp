// The daemon's compact terminal status: a few lines sized for a terminal
// of `width` columns and `height` rows (demtrackd reads both from the
// terminal at every redraw) — header, pipeline figures, one line
// per device (slot, state, rate, drops, decode errors, latency; its last
// error or state reason on an indented line), joints per side, outputs,
// recording and the calibration step.
//
// The renderer only returns lines; the caller decides whether stdout is a
// terminal and, only then, draws them in place below the log
// (process/terminal_panel.hpp). Text from devices and files is sanitised
// (control characters become '?') so it cannot move the cursor.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "daemon/status/station_status.hpp"

namespace demtrack::daemon {

/// The view, one string per line, none longer than `width` columns
/// (counted in UTF-8 code points), no newlines. width ≥ 40. The
/// calibration line shows "step n/m" and wraps its instruction at words.
/// `height` > 0: at most that many lines (fit_height()).
std::vector<std::string> render_status(const StationStatus& status, std::size_t width = 80,
                                       std::size_t height = 0);

/// At most `height` lines (0 = all): device reason lines are dropped
/// first (error lines stay), then the end is cut and the last line says
/// how many were hidden; the header always stays.
std::vector<std::string> fit_height(std::vector<std::string> lines, std::size_t height);

/// One line for systemd's STATUS= (`systemctl status demtrackd`):
/// "pipeline stalled 2.3 s; ..." first when stalled, then frames, rate,
/// devices streaming and what was lost.
std::string status_summary(const StationStatus& status);

/// "1h02m03s", "4m05s", "12s".
std::string format_duration(double seconds);
/// "950 B", "12.3 kB", "4.5 MB", "1.2 GB" (powers of 1000).
std::string format_bytes(std::uint64_t bytes);

}  // namespace demtrack::daemon
