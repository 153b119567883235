// Names the calling thread, as `top -H`, `ps -T`, /proc/PID/task/TID/comm
// and debuggers show it: an operator (or a fault drill) can tell the
// pipeline thread from the readers and outputs.
#pragma once

#include <string_view>

namespace demtrack::daemon {

/// The pipeline thread's name (daemon/station/station.hpp).
inline constexpr std::string_view kPipelineThreadName = "dt-pipeline";

/// Sets the calling thread's name; the kernel keeps at most 15 bytes, so a
/// longer name is cut. Best effort: a failure changes nothing else.
void name_this_thread(std::string_view name);

}  // namespace demtrack::daemon
