#include "daemon/process/terminal_panel.hpp"

#include <unistd.h>

#include <cerrno>

namespace demtrack::daemon {

std::string TerminalPanel::erase_sequence(std::size_t rows) {
  if (rows == 0) return "";
  // CSI n F: to the start of the line n up (the panel's first row); then
  // each row cleared on its own (CSI 2 K, CSI E: the next line) and back
  // up. Not CSI J: a clear from the top of the screen is a "clear screen"
  // to tmux (scroll-on-clear), which would push the old panel into the
  // scrollback every time the panel fills the screen.
  const std::string up = "\x1b[" + std::to_string(rows) + "F";
  std::string out = up;
  for (std::size_t i = 0; i < rows; ++i) out += "\x1b[2K\x1b[E";
  out += up;
  return out;
}

std::string TerminalPanel::panel_text() const {
  std::string text;
  for (const auto& l : lines_) {
    text += l;
    text += '\n';
  }
  return text;
}

void TerminalPanel::write_all(int fd, std::string_view bytes) const {
  // A terminal that went away (EIO, EPIPE) only loses the view: nothing
  // to report it to but the terminal itself.
  while (!bytes.empty()) {
    const ssize_t n = ::write(fd, bytes.data(), bytes.size());
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return;
    bytes.remove_prefix(static_cast<std::size_t>(n));
  }
}

void TerminalPanel::draw(std::vector<std::string> lines) {
  const std::scoped_lock lock(mutex_);
  std::string out = erase_sequence(lines_.size());
  lines_ = std::move(lines);
  out += panel_text();
  write_all(panel_fd_, out);  // one write: no half-drawn panel on screen
}

void TerminalPanel::log(std::string_view text) {
  const std::scoped_lock lock(mutex_);
  if (lines_.empty()) {
    write_all(log_fd_, text);
    return;
  }
  // Written in this order on their own descriptors: the terminal receives
  // the erase before the log line and the log line before the panel.
  write_all(panel_fd_, erase_sequence(lines_.size()));
  write_all(log_fd_, text);
  write_all(panel_fd_, panel_text());
}

}  // namespace demtrack::daemon
