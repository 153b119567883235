// `demtrack recover FILE [-o OUT]`: rebuilds a cut or damaged recording
// into a valid, indexed one (sim/mcap/mcap_recover.hpp) and says how many
// messages were saved and where the input stopped being readable.
//
// OUT defaults to FILE with ".recovered.mcap" in place of ".mcap".
// Exit codes: 0 rebuilt (the input may have been damaged: see the report);
// 1 nothing could be rebuilt (unreadable input, not MCAP, OUT = FILE, or
// the output could not be written).
#pragma once

#include <iosfwd>
#include <string>

namespace CLI {
class App;
}

namespace demtrack::daemon {

struct RecoverOptions {
  std::string input;
  std::string output;     ///< "" = default (see above)
  bool progress = false;  ///< a progress bar on `err` (the CLI: when stderr is a terminal)
};

/// The default output path for `input`.
std::string default_recover_output(const std::string& input);

int run_recover(const RecoverOptions& options, std::ostream& out, std::ostream& err);

void add_recover_command(CLI::App& app, int& exit_code);

}  // namespace demtrack::daemon
