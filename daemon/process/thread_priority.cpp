#include "daemon/process/thread_priority.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/resource.h>

#include <cerrno>
#include <cstring>
#include <system_error>

namespace demtrack::daemon {

std::optional<std::string> make_this_thread_realtime(int priority) {
  if (priority < 1 || priority > kMaxRealtimePriority) {
    return "real-time priority " + std::to_string(priority) + " is out of range 1.." +
           std::to_string(kMaxRealtimePriority);
  }
  sched_param param{};
  param.sched_priority = priority;
  const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param);
  if (rc == 0) return std::nullopt;
  if (rc == EPERM) {
    rlimit limit{};
    getrlimit(RLIMIT_RTPRIO, &limit);
    return "SCHED_FIFO priority " + std::to_string(priority) + " not permitted (RLIMIT_RTPRIO is " +
           std::to_string(limit.rlim_cur) +
           "; grant it with LimitRTPRIO= in the systemd unit, an rtprio line in "
           "/etc/security/limits.d, or CAP_SYS_NICE)";
  }
  return "SCHED_FIFO priority " + std::to_string(priority) + ": " +
         std::generic_category().message(rc);
}

}  // namespace demtrack::daemon
