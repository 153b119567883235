#include "daemon/cli/stations_command.hpp"

#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>
#include <memory>

namespace demtrack::daemon {

namespace {

std::string hz(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f Hz", v);
  return buf;
}

}  // namespace

int run_stations_command(const StationDirectoryOptions& options, std::ostream& out,
                         std::ostream& err) {
  StationDirectory d;
  std::string error;
  if (!list_stations(options, d, error)) {
    err << "demtrack stations: " << error << '\n';
    return 2;
  }
  out << "DDS domain " << options.domain << ": " << d.stations.size()
      << (d.stations.size() == 1 ? " station" : " stations") << '\n';
  for (const ListedStation& s : d.stations) {
    const StationAnnouncement& a = s.announcement;
    out << s.name << "  user " << a.user << "  " << a.source << "  " << a.pipeline_state
        << "  frames " << hz(a.frame_rate_hz) << " (" << a.frames << ")  dds "
        << hz(s.output_rate_hz) << "  lease " << s.lease_ms / 1000.0 << " s\n";
    for (const StationAnnouncement::Device& dev : a.devices) {
      out << "    " << dev.slot << "  " << dev.state << "  " << hz(dev.rate_hz) << '\n';
    }
  }
  if (d.ignored > 0) {
    err << "demtrack stations: ignored " << d.ignored << " malformed announcement"
        << (d.ignored == 1 ? "" : "s") << " (last: " << d.last_ignored << ")\n";
  }
  if (d.inconsistent_topics > 0) {
    err << "demtrack stations: ignored " << d.inconsistent_topics
        << " writer(s) of another type on the stations topic\n";
  }
  if (d.expired > 0) {
    err << "demtrack stations: " << d.expired << " station(s) silent longer than their lease\n";
  }
  return 0;
}

void add_stations_command(CLI::App& app, int& exit_code) {
  auto opts = std::make_shared<StationDirectoryOptions>();
  CLI::App* cmd = app.add_subcommand("stations", "List the stations on a DDS domain");
  cmd->add_option("--domain", opts->domain, "DDS domain id (0 … 232)")->capture_default_str();
  cmd->add_option("--interface", opts->interfaces,
                  "network interface (name or IPv4 address) to listen on; repeatable; "
                  "default: loopback only, like [[output.dds]]");
  cmd->add_option("--listen", opts->listen_s, "seconds to listen for announcements")
      ->check(CLI::Range(0.2, 30.0))
      ->capture_default_str();
  cmd->footer(
      "Every demtrackd with an [[output.dds]] announces its station every second; one that "
      "stops is dropped at once, one killed or hung when its lease runs out.\n"
      "Exit codes: 0 listed (also none); 2 the domain could not be joined (or no Cyclone DDS "
      "in this build).");
  cmd->callback(
      [opts, &exit_code] { exit_code = run_stations_command(*opts, std::cout, std::cerr); });
}

}  // namespace demtrack::daemon
