// demtrackd's configuration is read with the project's one strict TOML
// reader (devices/toml/toml_checker.hpp), so its errors read exactly like
// those of device profiles and calibration files
// ("file:line:column: key 'a.b': expected ..."). These names are the
// daemon's words for it.
#pragma once

#include "devices/toml/toml_checker.hpp"
#include "devices/toml/toml_error.hpp"

namespace demtrack::daemon {

/// A configuration error; same shape and to_string() as a profile error.
using ConfigError = TomlError;

/// Reads values out of the configuration's tables, recording an error for every problem.
using ConfigChecker = TomlChecker;

}  // namespace demtrack::daemon
