// What the guest tests of our transports share: the Connection test
// support of tests/drivers (event log, draining, bounded waits), plus the
// guest's connection options. Bounds are generous because the guest runs
// on an emulated CPU (TCG) that a busy host may deschedule; they bound a
// hang, they are not a measurement.
#pragma once

#include <chrono>
#include <cstdio>
#include <string>

#include "drivers/connection.hpp"
#include "tests/drivers/connection_test_support.hpp"
#include "tests/vm/vm_env.hpp"

namespace demtrack::vm {

using namespace std::chrono_literals;
using drivers::test_support::drain;
using drivers::test_support::EventLog;
using drivers::test_support::eventually;

/// Connection options for the guest: quick back-off, and a watchdog
/// (stall_after) long enough that an emulated CPU's hiccup is not a stall.
inline drivers::ConnectionOptions guest_options(std::string name, drivers::DeviceMatcher matcher) {
  return drivers::test_support::quick_options(std::move(name), std::move(matcher), 2s, 50ms);
}

/// Waits until udevd has handled every queued event (udevadm settle). A
/// hotplug storm leaves a queue that the emulated CPU takes seconds to
/// drain, and libusb learns of arrivals only from udevd's events: the USB
/// cases after a storm would wait behind it. The guest's tests run in a
/// chroot, where udevadm ignores requests unless told not to.
inline void settle_udev() {
  // run() gives a program 30 s: ask for 20 s at a time, for up to 2 min.
  CommandResult r;
  for (int i = 0; i < 6; ++i) {
    r = run({"env", "SYSTEMD_IGNORE_CHROOT=1", "udevadm", "settle", "--timeout=20"});
    if (r.exit_code == 0) return;
  }
  std::printf("udevadm settle: exit %d: %s\n", r.exit_code, r.output.c_str());
}

}  // namespace demtrack::vm
