# sim/ builds on devices/ (codecs) and fusion/ (kinematics, DEM).
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)
# zlib: crc32 for MCAP's CRC-32 checksums.
pkg_check_modules(ZLIB REQUIRED IMPORTED_TARGET zlib)
demtrack_library(demtrack_sim ${CMAKE_CURRENT_SOURCE_DIR})
demtrack_link(demtrack_sim demtrack_devices demtrack_fusion PkgConfig::ZSTD PkgConfig::LZ4 PkgConfig::ZLIB
              nlohmann_json::nlohmann_json)
