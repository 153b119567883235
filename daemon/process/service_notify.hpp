// systemd supervision (Type=notify, packaging/systemd/demtrackd.service):
// READY=1 once demtrackd runs, STATUS= lines for `systemctl status`,
// WATCHDOG=1 pings and STOPPING=1, through libsystemd's sd_notify. Each
// is a no-op when the daemon was not started by systemd ($NOTIFY_SOCKET
// unset) or the build has no libsystemd (scripts/install-deps installs
// libsystemd-dev).
#pragma once

#include <cstdint>
#include <string_view>

namespace demtrack::daemon {

/// True when this build talks to systemd (libsystemd was found).
bool service_notify_supported();
/// READY=1 with a STATUS= line.
void notify_ready(std::string_view status);
/// STATUS=<text> (one line; `systemctl status` shows it).
void notify_status(std::string_view status);
/// WATCHDOG=1. Thread-safe: the pipeline thread calls it from its own loop,
/// so a hung pipeline (not merely a live main thread) stops the pings.
void notify_watchdog();
/// STOPPING=1.
void notify_stopping();
/// How often to ping (ns): half the WatchdogSec= systemd asked for
/// ($WATCHDOG_USEC, for this process); 0 when there is no watchdog.
std::int64_t watchdog_ping_period_ns();

}  // namespace demtrack::daemon
