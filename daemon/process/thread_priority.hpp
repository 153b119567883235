// Real-time scheduling for the threads on the packet → output path (the
// pipeline thread, each output's thread). Under load a normal (CFS) thread
// that was woken for a frame can wait for a time slice for milliseconds;
// a SCHED_FIFO thread runs as soon as it is runnable, which is what keeps
// the added latency's tail short on a busy training PC.
//
// Needs CAP_SYS_NICE or an RLIMIT_RTPRIO of at least the priority (the
// shipped systemd unit sets LimitRTPRIO=); without it the thread keeps its
// normal policy and the caller gets the reason.
#pragma once

#include <optional>
#include <string>

namespace demtrack::daemon {

/// Highest priority demtrackd asks for: well below the kernel's own
/// real-time threads (50 for threaded IRQs), so device interrupts still
/// preempt the daemon.
inline constexpr int kMaxRealtimePriority = 40;

/// Puts the calling thread under SCHED_FIFO at `priority` (1 ..
/// kMaxRealtimePriority). Returns nullopt on success, else why not (an
/// out-of-range priority, or the permission missing, with what grants it).
std::optional<std::string> make_this_thread_realtime(int priority);

}  // namespace demtrack::daemon
