// demtrackd: the tracking daemon.
//   demtrackd [-c FILE] [--log-level L] [--no-status-view] [--duration S]
//             [--realtime-priority N]
// Exit codes: 0 clean shutdown, 1 configuration error, 2 runtime error
// (daemon/cli/run_command.hpp).
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <iostream>

#include "daemon/cli/run_command.hpp"
#include "daemon/process/signals.hpp"
#include "daemon/process/thread_priority.hpp"

// A function-try-block: setting up the options can throw too (out of
// memory), and that ends demtrackd with exit 2 like any runtime error.
int main(int argc, char** argv) try {
  // Before anything writes: a reader that leaves our stdout, stderr or a
  // recording FIFO is an EPIPE for that write, not the end of the process.
  if (!demtrack::daemon::ignore_sigpipe()) {
    std::perror("demtrackd: cannot ignore SIGPIPE");
    return 2;
  }
  CLI::App app{"demtrackd: hand and arm tracking daemon"};
  demtrack::daemon::RunOptions o;
  app.add_option("-c,--config", o.config_file, demtrack::daemon::kConfigOptionHelp);
  app.add_option("--log-level", o.log_level, "trace, debug, info, warn, error, critical, off");
  app.add_flag("!--no-status-view", o.status_view, "no live status view on the terminal");
  app.add_option("--duration", o.duration_s, "stop after S seconds (0: run until SIGTERM)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--realtime-priority", o.realtime_priority,
                 "SCHED_FIFO priority (1-40) of the pipeline and output threads; 0: normal")
      ->check(CLI::Range(0, demtrack::daemon::kMaxRealtimePriority));
  app.footer(demtrack::daemon::kDaemonExitCodesHelp);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : demtrack::daemon::kExitConfigError;
  }
  try {
    return demtrack::daemon::run_daemon(o, std::cerr);
  } catch (const std::exception& e) {
    // What run_daemon did not expect (out of memory, a filesystem failure)
    // is a runtime error with its text, not abort().
    std::cerr << "demtrackd: unexpected error: " << e.what() << '\n';
    return 2;
  }
} catch (...) {
  std::fputs("demtrackd: unexpected error while starting\n", stderr);
  return 2;
}
