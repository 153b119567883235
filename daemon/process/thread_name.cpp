#include "daemon/process/thread_name.hpp"

#include <pthread.h>

#include <string>

namespace demtrack::daemon {

void name_this_thread(std::string_view name) {
  constexpr std::size_t kMax = 15;  // TASK_COMM_LEN - 1
  const std::string cut(name.substr(0, kMax));
  (void)pthread_setname_np(pthread_self(), cut.c_str());
}

}  // namespace demtrack::daemon
