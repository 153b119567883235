// `demtrack stations [--domain N] [--interface NAME]... [--listen S]`:
// lists every station announcing itself on a DDS domain
// (daemon/outputs/dds/station_directory.hpp) with its user, source,
// pipeline state, rates and devices. Exit code: 0 listed (also none),
// 2 the domain could not be joined or the build has no Cyclone DDS.
#pragma once

#include <iosfwd>

#include "daemon/outputs/dds/station_directory.hpp"

namespace CLI {
class App;
}

namespace demtrack::daemon {

int run_stations_command(const StationDirectoryOptions& options, std::ostream& out,
                         std::ostream& err);

/// Registers `stations` on the `demtrack` app.
void add_stations_command(CLI::App& app, int& exit_code);

}  // namespace demtrack::daemon
