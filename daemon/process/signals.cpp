#include "daemon/process/signals.hpp"

#include <poll.h>
#include <pthread.h>
#include <signal.h>
#include <sys/signalfd.h>
#include <unistd.h>

#include <cstring>

namespace demtrack::daemon {

bool ignore_sigpipe() noexcept {
  struct sigaction ignore {};
  ignore.sa_handler = SIG_IGN;
  sigemptyset(&ignore.sa_mask);
  return sigaction(SIGPIPE, &ignore, nullptr) == 0;
}

static_assert(sizeof(sigset_t) <= 128, "sigset_t larger than the saved mask buffer");

SignalWatcher::SignalWatcher() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGTERM);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGHUP);
  sigset_t old;
  if (pthread_sigmask(SIG_BLOCK, &set, &old) != 0) return;
  std::memcpy(old_mask_, &old, sizeof(old));
  fd_ = signalfd(-1, &set, SFD_CLOEXEC | SFD_NONBLOCK);
}

SignalWatcher::~SignalWatcher() {
  if (fd_ >= 0) {
    close(fd_);
    sigset_t old;
    std::memcpy(&old, old_mask_, sizeof(old));
    pthread_sigmask(SIG_SETMASK, &old, nullptr);
  }
}

SignalRequest SignalWatcher::wait(std::chrono::milliseconds timeout) {
  if (fd_ < 0) return SignalRequest::none;
  pollfd p{fd_, POLLIN, 0};
  if (poll(&p, 1, static_cast<int>(timeout.count())) <= 0) return SignalRequest::none;
  signalfd_siginfo info{};
  if (read(fd_, &info, sizeof(info)) != static_cast<ssize_t>(sizeof(info))) {
    return SignalRequest::none;
  }
  last_ = static_cast<int>(info.ssi_signo);
  if (last_ == SIGHUP) return SignalRequest::reload;
  return SignalRequest::stop;
}

}  // namespace demtrack::daemon
