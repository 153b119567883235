// spdlog set-up for demtrackd and the demtrack CLI: one colourless line
// per event on stderr ("2026-12-13T06:20:01.123Z info  right_glove
// [hid:…] streaming: first packet"), level from --log-level.
#pragma once

#include <optional>
#include <string>
#include <string_view>

namespace demtrack::daemon {

/// "trace", "debug", "info", "warn", "error", "critical", "off".
/// nullopt with a message for anything else.
std::optional<std::string> setup_logging(std::string_view level);

}  // namespace demtrack::daemon
