#include "daemon/process/logging.hpp"

#include <spdlog/details/null_mutex.h>
#include <spdlog/sinks/base_sink.h>
#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>

#include <mutex>

#include "daemon/process/terminal_panel.hpp"

namespace demtrack::daemon {

namespace {

constexpr const char* kPattern = "%Y-%m-%dT%H:%M:%S.%eZ %-5l %v";

// Log lines into the terminal panel, which serialises them with the view.
class PanelSink final : public spdlog::sinks::base_sink<spdlog::details::null_mutex> {
 public:
  explicit PanelSink(std::shared_ptr<TerminalPanel> panel) : panel_(std::move(panel)) {}

 protected:
  void sink_it_(const spdlog::details::log_msg& msg) override {
    spdlog::memory_buf_t formatted;
    formatter_->format(msg, formatted);
    panel_->log(std::string_view(formatted.data(), formatted.size()));
  }
  void flush_() override {}  // the panel writes through at once

 private:
  std::shared_ptr<TerminalPanel> panel_;
};

std::optional<spdlog::level::level_enum> parse_level(std::string_view level) {
  const auto lvl = spdlog::level::from_str(std::string(level));
  // from_str returns off for unknown names; only "off" itself means off.
  if (lvl == spdlog::level::off && level != "off") return std::nullopt;
  return lvl;
}

std::string unknown_level(std::string_view level) {
  return "unknown log level '" + std::string(level) +
         "'; expected trace, debug, info, warn, error, critical or off";
}

void install(std::shared_ptr<spdlog::logger> logger, spdlog::level::level_enum lvl) {
  logger->set_pattern(kPattern, spdlog::pattern_time_type::utc);
  logger->set_level(lvl);
  spdlog::set_default_logger(std::move(logger));
}

}  // namespace

std::optional<std::string> setup_logging(std::string_view level) {
  const auto lvl = parse_level(level);
  if (!lvl) return unknown_level(level);
  spdlog::drop("demtrack");  // set up again (tests, reload)
  install(spdlog::stderr_logger_mt("demtrack"), *lvl);
  return std::nullopt;
}

std::optional<std::string> setup_logging(std::string_view level,
                                         std::shared_ptr<TerminalPanel> panel) {
  const auto lvl = parse_level(level);
  if (!lvl) return unknown_level(level);
  spdlog::drop("demtrack");
  install(
      std::make_shared<spdlog::logger>("demtrack", std::make_shared<PanelSink>(std::move(panel))),
      *lvl);
  return std::nullopt;
}

}  // namespace demtrack::daemon
