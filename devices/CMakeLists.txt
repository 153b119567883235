# devices/ may use fusion/ types and the Packet vocabulary type.
demtrack_library(demtrack_devices ${CMAKE_CURRENT_SOURCE_DIR})
demtrack_link(demtrack_devices demtrack_fusion)

# Device profiles and calibration files are TOML, read through
# devices/toml/toml_checker.hpp, which the daemon's configuration reader and
# the checker's tests include too: PUBLIC, so each of them compiles
# toml++ with the package's TOML_HEADER_ONLY=0 / TOML_SHARED_LIB=1. The
# data headers (device_profile.hpp, calibration_file.hpp, toml_error.hpp)
# do not include toml++.
pkg_check_modules(TOMLPLUSPLUS REQUIRED IMPORTED_TARGET tomlplusplus)
target_link_libraries(demtrack_devices PUBLIC PkgConfig::TOMLPLUSPLUS)
