// `demtrack status [--socket PATH] [--json]`: asks a running demtrackd for
// its status over the status socket (daemon/status/status_server.hpp) and prints
// the terminal view (daemon/status/status_view.hpp), or with --json the raw
// document. Exit code: 0 printed, 1 no daemon / unreadable status.
#pragma once

#include <iosfwd>
#include <string>

namespace CLI {
class App;
}

namespace demtrack::daemon {

struct StatusCommandOptions {
  std::string socket;  ///< "": default_status_socket_path(), then system_status_socket_path()
  bool json = false;
  std::size_t width = 80;
};

int run_status_command(const StatusCommandOptions& options, std::ostream& out, std::ostream& err);

/// Registers `status` on the `demtrack` app.
void add_status_command(CLI::App& app, int& exit_code);

}  // namespace demtrack::daemon
