// `demtrack`: the command-line tool. Each subcommand lives in its own
// daemon/<name>_command.{hpp,cpp} and registers itself here.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <iostream>

#include "daemon/cli/accuracy_command.hpp"
#include "daemon/cli/calibrate_command.hpp"
#include "daemon/cli/config_command.hpp"
#include "daemon/cli/convert_command.hpp"
#include "daemon/cli/devices_command.hpp"
#include "daemon/cli/export_bvh_command.hpp"
#include "daemon/cli/export_csv_command.hpp"
#include "daemon/cli/imu_filter_command.hpp"
#include "daemon/cli/info_command.hpp"
#include "daemon/cli/record_command.hpp"
#include "daemon/cli/recover_command.hpp"
#include "daemon/cli/replay_command.hpp"
#include "daemon/cli/sim_command.hpp"
#include "daemon/cli/stations_command.hpp"
#include "daemon/cli/status_command.hpp"
#include "daemon/process/signals.hpp"

// A function-try-block: registering the commands can throw too (out of
// memory), and that ends demtrack with exit 2 like any unexpected error.
int main(int argc, char** argv) try {
  // Before anything writes: a reader that leaves our stdout, stderr or a
  // recording FIFO is an EPIPE for that write, not the end of the process.
  if (!demtrack::daemon::ignore_sigpipe()) {
    std::perror("demtrack: cannot ignore SIGPIPE");
    return 2;
  }
  CLI::App app{"demtrack: hand and arm tracking tools"};
  app.require_subcommand(1);
  app.footer("Each subcommand's --help lists its exit codes (demtrack SUBCOMMAND --help).");
  int exit_code = 0;
  demtrack::daemon::add_imu_filter_command(app, exit_code);
  demtrack::daemon::add_info_command(app, exit_code);
  demtrack::daemon::add_recover_command(app, exit_code);
  demtrack::daemon::add_convert_command(app, exit_code);
  demtrack::daemon::add_export_bvh_command(app, exit_code);
  demtrack::daemon::add_export_csv_command(app, exit_code);
  demtrack::daemon::add_check_config_command(app, exit_code);
  demtrack::daemon::add_status_command(app, exit_code);
  demtrack::daemon::add_stations_command(app, exit_code);
  demtrack::daemon::add_devices_command(app, exit_code);
  demtrack::daemon::add_sim_command(app, exit_code);
  demtrack::daemon::add_replay_command(app, exit_code);
  demtrack::daemon::add_record_command(app, exit_code);
  demtrack::daemon::add_calibrate_command(app, exit_code);
  demtrack::daemon::add_accuracy_command(app, exit_code);
  // Subcommands run inside parse(); an error none of them expected (out of
  // memory, a filesystem failure) ends the tool with its text, not abort().
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    std::cerr << "demtrack: unexpected error: " << e.what() << '\n';
    return 2;
  }
  return exit_code;
} catch (...) {
  std::fputs("demtrack: unexpected error while starting\n", stderr);
  return 2;
}
