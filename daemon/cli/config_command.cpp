#include "daemon/cli/config_command.hpp"

#include <CLI/CLI.hpp>
#include <iostream>
#include <memory>
#include <ostream>

#include "daemon/config/config_loader.hpp"
#include "daemon/config/config_profiles.hpp"
#include "daemon/station/config_pipeline.hpp"

namespace demtrack::daemon {

int run_check_config(const CheckConfigOptions& options, std::ostream& out, std::ostream& err) {
  const ConfigLoadResult r = load_config(options.file);
  if (!r.config) {
    for (const auto& e : r.errors) err << e.to_string() << '\n';
    err << options.file << ": " << r.errors.size() << (r.errors.size() == 1 ? " error" : " errors")
        << '\n';
    return 1;
  }
  const DaemonConfig& c = *r.config;
  // Broken profile files are skipped at run time; say so here.
  const ProfileCatalog catalog = load_profile_catalog(profile_search_dirs(c.profile_dirs));
  for (const auto& e : catalog.errors) err << "warning: profile skipped: " << e.to_string() << '\n';

  std::size_t slots = 0;
  if (c.source != SourceKind::replay) {
    std::string why;
    const auto pc = to_pipeline_config(c, why);
    if (!pc) {
      err << options.file << ": pipeline: " << why << '\n';
      err << options.file << ": 1 error\n";
      return 1;
    }
    slots = pc->devices.size();
  }
  if (!options.quiet) {
    out << options.file << ": ok (source " << to_string(c.source);
    if (c.source != SourceKind::replay) out << ", " << slots << " device slots";
    out << ", " << c.vmc.size() + c.dem_streams.size() + c.dds.size() << " outputs"
        << (c.recording.enabled ? ", recording" : "") << ")\n";
  }
  return 0;
}

void add_check_config_command(CLI::App& app, int& exit_code) {
  auto opts = std::make_shared<CheckConfigOptions>();
  CLI::App* cmd = app.add_subcommand(
      "check-config", "Validate a demtrackd configuration file; print every error (exit 1 if any)");
  cmd->add_option("FILE", opts->file, "configuration file (TOML, daemon/config/README.md)")
      ->required();
  cmd->add_flag("-q,--quiet", opts->quiet, "print nothing when the file is valid");
  cmd->footer(
      "Exit codes: 0 valid; 1 the file has errors (each printed as FILE:LINE:COLUMN: key: what "
      "is wrong) or cannot be read.");
  cmd->callback([opts, &exit_code] { exit_code = run_check_config(*opts, std::cout, std::cerr); });
}

}  // namespace demtrack::daemon
