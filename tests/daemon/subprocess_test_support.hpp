// Process-level tests: start one of our programs (its path comes from
// CMake, tests/daemon/CMakeLists.txt), capture its stdout and stderr
// through pipes, wait for it or kill it.
#pragma once

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

extern char** environ;

namespace demtrack::daemon::test {

inline std::int64_t monotonic_now_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

/// A running child with its stdout and stderr on pipes (read as it runs,
/// so a chatty child never blocks on a full pipe).
class Child {
 public:
  /// Starts `argv[0]` with `argv`, in this process's environment plus
  /// `extra_env` ("NAME=value", set without setenv(), which is not
  /// thread-safe); ok() false (and error()) when it could not.
  explicit Child(const std::vector<std::string>& argv,
                 const std::vector<std::string>& extra_env = {}) {
    int out[2], err[2];
    if (::pipe2(out, O_CLOEXEC) != 0 || ::pipe2(err, O_CLOEXEC) != 0) {
      error_ = "pipe failed";
      return;
    }
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_adddup2(&fa, out[1], STDOUT_FILENO);
    posix_spawn_file_actions_adddup2(&fa, err[1], STDERR_FILENO);
    posix_spawn_file_actions_addopen(&fa, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
    std::vector<char*> args;
    args.reserve(argv.size() + 1);
    for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    std::vector<char*> env;
    for (char** e = environ; *e != nullptr; ++e) env.push_back(*e);
    for (const auto& e : extra_env) env.push_back(const_cast<char*>(e.c_str()));
    env.push_back(nullptr);
    const int rc = posix_spawn(&pid_, args[0], &fa, nullptr, args.data(), env.data());
    posix_spawn_file_actions_destroy(&fa);
    ::close(out[1]);
    ::close(err[1]);
    out_fd_ = out[0];
    err_fd_ = err[0];
    if (rc != 0) {
      error_ = "posix_spawn " + argv[0] + " failed: " + std::to_string(rc);
      pid_ = -1;
    }
  }
  ~Child() {
    if (pid_ > 0 && !exited_) {
      ::kill(pid_, SIGKILL);
      wait();
    }
    if (out_fd_ >= 0) ::close(out_fd_);
    if (err_fd_ >= 0) ::close(err_fd_);
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;

  bool ok() const { return pid_ > 0; }
  const std::string& error() const { return error_; }
  pid_t pid() const { return pid_; }

  /// Reads what is available for up to `timeout_ms`; false once both pipes closed.
  bool pump(int timeout_ms) {
    pollfd p[2] = {{out_fd_, POLLIN, 0}, {err_fd_, POLLIN, 0}};
    if (out_fd_ < 0 && err_fd_ < 0) return false;
    if (::poll(p, 2, timeout_ms) <= 0) return true;
    read_from(out_fd_, p[0].revents, stdout_);
    read_from(err_fd_, p[1].revents, stderr_);
    return out_fd_ >= 0 || err_fd_ >= 0;
  }
  /// Pumps until stdout contains `text` or `timeout_ms` passed.
  bool wait_for_stdout(const std::string& text, int timeout_ms) {
    const std::int64_t end = monotonic_now_ns() + std::int64_t{timeout_ms} * 1'000'000;
    while (stdout_.find(text) == std::string::npos) {
      const std::int64_t left_ms = (end - monotonic_now_ns()) / 1'000'000;
      if (left_ms <= 0 || !pump(static_cast<int>(left_ms))) {
        return stdout_.find(text) != std::string::npos;
      }
    }
    return true;
  }
  /// Waits for the exit (pumping the pipes); the exit code, or 128 + signal.
  int wait() {
    while (pump(50)) {
    }
    int status = 0;
    while (::waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
    }
    exited_ = true;
    if (WIFEXITED(status)) return WEXITSTATUS(status);
    if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
    return -1;
  }
  const std::string& out() const { return stdout_; }
  const std::string& err() const { return stderr_; }

 private:
  static void read_from(int& fd, short revents, std::string& into) {
    if (fd < 0 || revents == 0) return;
    char buf[4096];
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n > 0) {
      into.append(buf, static_cast<std::size_t>(n));
    } else if (n == 0 || (n < 0 && errno != EINTR && errno != EAGAIN)) {
      ::close(fd);
      fd = -1;
    }
  }

  pid_t pid_ = -1;
  int out_fd_ = -1, err_fd_ = -1;
  bool exited_ = false;
  std::string error_;
  std::string stdout_, stderr_;
};

struct RunResult {
  int code = -1;
  std::string out, err;
};

/// Runs a program to its end (environment: as Child's).
inline RunResult run_program(const std::vector<std::string>& argv,
                             const std::vector<std::string>& extra_env = {}) {
  Child c(argv, extra_env);
  RunResult r;
  if (!c.ok()) {
    r.err = c.error();
    return r;
  }
  r.code = c.wait();
  r.out = c.out();
  r.err = c.err();
  return r;
}

}  // namespace demtrack::daemon::test
