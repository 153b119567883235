// Where demtrack's shipped data files are, found at run time from the
// running program's own path (/proc/self/exe), so an installed package, a
// copy of it under another prefix and a build tree each find their own
// files and no build machine's path is compiled into a program.
//
//   installed: PREFIX/bin/<program>  →  PREFIX/share/demtrack/{profiles,dbc},
//              the configuration in PREFIX/etc/demtrack (PREFIX = /usr:
//              /etc/demtrack, also under a relocated root such as ROOT/usr)
//   build tree: a CMakeCache.txt in the program's folder or up to four
//              folders above it names the source tree (demtrack_SOURCE_DIR)
#pragma once

#include <optional>
#include <string>

namespace demtrack {

/// PREFIX when the running program is PREFIX/bin/<name> and PREFIX holds
/// share/demtrack/profiles; nullopt otherwise (a build tree, a copy).
std::optional<std::string> installed_prefix();

/// The source tree of the build tree the running program sits in (read
/// from the build tree's CMakeCache.txt, checked to hold devices/profiles);
/// nullopt for an installed program or one copied out of its build tree.
std::optional<std::string> build_source_tree();

/// The configuration folder of an installation at `prefix`: /etc/demtrack
/// for /usr, ROOT/etc/demtrack for ROOT/usr, else prefix/etc/demtrack.
std::string installed_config_dir(const std::string& prefix);

/// The folder of the running program's executable ("" when
/// /proc/self/exe cannot be read).
std::string program_dir();

}  // namespace demtrack
