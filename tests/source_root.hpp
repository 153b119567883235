// The source tree's absolute path, for tests, benchmarks and fuzz targets
// that read files the project ships (device profiles, the DBC, udev rules,
// configuration examples). It comes from one translation unit
// (tests/source_root.cpp, library demtrack_source_root) compiled with the
// path as a definition. __FILE__ does not serve: builds go through ccache
// with CCACHE_BASEDIR (cmake/DemtrackCcache.cmake), which compiles each
// file by its path relative to the build folder; and one absolute path in
// every test's flags would make each checkout's objects differ and defeat
// the shared cache.
#pragma once

#include <string>

namespace demtrack::test {

/// The project root this build was configured from, e.g. "/work/main".
const std::string& source_root();

/// The shared development material beside the project root
/// (<root>/../shared: benchmark trials, motion-capture clips), read by path
/// and never copied into the project; it may be missing.
std::string shared_dir();

}  // namespace demtrack::test
