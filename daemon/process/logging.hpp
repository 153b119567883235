// spdlog set-up for demtrackd and the demtrack CLI: one colourless line
// per event on stderr ("2026-12-13T06:20:01.123Z info  right_glove
// [hid:…] streaming: first packet"), level from --log-level.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <string_view>

namespace demtrack::daemon {

class TerminalPanel;

/// "trace", "debug", "info", "warn", "error", "critical", "off".
/// nullopt with a message for anything else.
std::optional<std::string> setup_logging(std::string_view level);

/// Sends every log line through `panel` (printed above the status view
/// instead of under its next redraw), same format and level `level`.
/// Call before the threads that log start. nullopt or a message as above.
std::optional<std::string> setup_logging(std::string_view level,
                                         std::shared_ptr<TerminalPanel> panel);

}  // namespace demtrack::daemon
