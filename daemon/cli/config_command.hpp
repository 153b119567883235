// `demtrack check-config FILE`: loads and validates a demtrackd
// configuration exactly as the daemon would — the TOML schema, the named
// profiles, and the pipeline it builds — and prints every problem as
// "file:line:column: key 'a.b': ..." on stderr.
// Exit code: 0 valid, 1 invalid (or unreadable).
#pragma once

#include <iosfwd>
#include <string>

namespace CLI {
class App;
}

namespace demtrack::daemon {

struct CheckConfigOptions {
  std::string file;
  bool quiet = false;  ///< no summary line on success
};

/// Runs the check; the summary goes to `out`, errors and warnings to `err`.
int run_check_config(const CheckConfigOptions& options, std::ostream& out, std::ostream& err);

/// Registers `check-config` on the `demtrack` app.
void add_check_config_command(CLI::App& app, int& exit_code);

}  // namespace demtrack::daemon
