// One problem found in a TOML file (device profile, user calibration,
// demtrackd configuration): where it is and what was expected. Plain data
// without toml++, so every header may carry these; TomlChecker
// (devices/toml/toml_checker.hpp) produces them.
#pragma once

#include <string>

namespace demtrack {

struct TomlError {
  std::string file;
  int line = 0;  ///< 1-based; 0 when the whole file is concerned
  int column = 0;
  std::string key;  ///< dotted key path ("match.vid", "imu[1].axes"); empty for syntax errors
  std::string message;

  /// "file:line:column: key 'match.vid': expected ..." (no "key '...': " when key is empty).
  std::string to_string() const;
};

}  // namespace demtrack
