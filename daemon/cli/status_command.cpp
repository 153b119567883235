#include "daemon/cli/status_command.hpp"

#include <CLI/CLI.hpp>
#include <iostream>
#include <memory>
#include <optional>
#include <vector>

#include "daemon/status/status_json.hpp"
#include "daemon/status/status_server.hpp"
#include "daemon/status/status_view.hpp"

namespace demtrack::daemon {

int run_status_command(const StatusCommandOptions& options, std::ostream& out, std::ostream& err) {
  // Unspecified: the user's own daemon first, then the system service's.
  std::vector<std::string> paths{options.socket};
  if (options.socket.empty()) {
    paths = {default_status_socket_path()};
    for (const std::string& p : {system_status_socket_path(), user_fallback_status_socket_path()}) {
      if (p != paths[0]) paths.push_back(p);
    }
  }
  std::string error;
  std::optional<std::string> doc;
  std::string path;
  for (const auto& p : paths) {
    path = p;
    doc = fetch_status(p, error);
    if (doc) break;
  }
  if (!doc) {
    err << "demtrack status: " << error << '\n';
    return 1;
  }
  if (options.json) {
    out << *doc << '\n';
    return 0;
  }
  const auto status = parse_status_json(*doc, error);
  if (!status) {
    err << "demtrack status: " << path << ": " << error << '\n';
    return 1;
  }
  for (const auto& line : render_status(*status, options.width)) out << line << '\n';
  return 0;
}

void add_status_command(CLI::App& app, int& exit_code) {
  auto opts = std::make_shared<StatusCommandOptions>();
  CLI::App* cmd = app.add_subcommand("status", "Show a running demtrackd's status");
  cmd->add_option("--socket", opts->socket,
                  "status socket (default: $XDG_RUNTIME_DIR/demtrackd.sock, then "
                  "/run/demtrackd/demtrackd.sock, then /tmp/demtrackd-<uid>.sock)");
  cmd->add_flag("--json", opts->json, "print the raw JSON document");
  cmd->footer(
      "Exit codes: 0 shown; 1 no demtrackd answered (not running, or the socket is not "
      "readable: join group demtrack) or its answer could not be read.");
  cmd->callback(
      [opts, &exit_code] { exit_code = run_status_command(*opts, std::cout, std::cerr); });
}

}  // namespace demtrack::daemon
