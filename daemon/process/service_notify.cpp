#include "daemon/process/service_notify.hpp"

#include <string>

#ifdef DEMTRACK_HAVE_SYSTEMD
#include <systemd/sd-daemon.h>
#endif

namespace demtrack::daemon {

namespace {

void notify(const std::string& state) {
#ifdef DEMTRACK_HAVE_SYSTEMD
  // unset_environment 0: every later call needs $NOTIFY_SOCKET too. The
  // result is not acted on: without a supervisor there is no one to tell.
  (void)sd_notify(0, state.c_str());
#else
  (void)state;
#endif
}

// A status is one line: a newline would start another assignment.
std::string one_line(std::string_view text) {
  std::string s(text);
  for (char& c : s) {
    if (c == '\n' || c == '\r') c = ' ';
  }
  return s;
}

}  // namespace

bool service_notify_supported() {
#ifdef DEMTRACK_HAVE_SYSTEMD
  return true;
#else
  return false;
#endif
}

void notify_ready(std::string_view status) { notify("READY=1\nSTATUS=" + one_line(status)); }

void notify_status(std::string_view status) { notify("STATUS=" + one_line(status)); }

void notify_watchdog() { notify("WATCHDOG=1"); }

void notify_stopping() { notify("STOPPING=1"); }

std::int64_t watchdog_ping_period_ns() {
#ifdef DEMTRACK_HAVE_SYSTEMD
  std::uint64_t usec = 0;
  if (sd_watchdog_enabled(0, &usec) > 0 && usec > 0) {
    return static_cast<std::int64_t>(usec) * 1000 / 2;
  }
#endif
  return 0;
}

}  // namespace demtrack::daemon
