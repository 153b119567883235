#include "daemon/process/logging.hpp"

#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>

namespace demtrack::daemon {

std::optional<std::string> setup_logging(std::string_view level) {
  const auto lvl = spdlog::level::from_str(std::string(level));
  // from_str returns off for unknown names; only "off" itself means off.
  if (lvl == spdlog::level::off && level != "off") {
    return "unknown log level '" + std::string(level) +
           "'; expected trace, debug, info, warn, error, critical or off";
  }
  spdlog::drop("demtrack");  // set up again (tests, reload)
  auto logger = spdlog::stderr_logger_mt("demtrack");
  logger->set_pattern("%Y-%m-%dT%H:%M:%S.%eZ %-5l %v", spdlog::pattern_time_type::utc);
  logger->set_level(lvl);
  spdlog::set_default_logger(logger);
  return std::nullopt;
}

}  // namespace demtrack::daemon
