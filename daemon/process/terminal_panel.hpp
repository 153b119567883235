// A panel kept at the bottom of a terminal, below the log: demtrackd's
// status view. The log (stderr) and the panel (stdout) share one screen
// and one cursor, so a log line written while the panel is on screen
// would be overwritten by the panel's next redraw. Both therefore go
// through here: a log line first erases the panel, is printed where the
// panel began, and the panel is drawn again below it — log lines stay in
// the terminal's scrollback, the panel always follows the last of them.
#pragma once

#include <cstddef>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

namespace demtrack::daemon {

class TerminalPanel {
 public:
  /// Writes the panel to `panel_fd` and log lines to `log_fd` (usually
  /// STDOUT_FILENO and STDERR_FILENO; they may be the same terminal).
  TerminalPanel(int panel_fd, int log_fd) : panel_fd_(panel_fd), log_fd_(log_fd) {}

  /// Replaces the panel: erases the previous one, draws `lines` (each one
  /// terminal row: no newlines, no wider than the terminal).
  void draw(std::vector<std::string> lines);

  /// Prints `text` (one or more lines, each ending in '\n') above the
  /// panel, which is drawn again below it. Safe from any thread.
  void log(std::string_view text);

  /// ANSI sequence that clears the `rows` rows above the cursor (printed
  /// with trailing newlines) and leaves the cursor at the first of them
  /// ("" for 0).
  static std::string erase_sequence(std::size_t rows);

 private:
  void write_all(int fd, std::string_view bytes) const;
  std::string panel_text() const;

  int panel_fd_;
  int log_fd_;
  std::mutex mutex_;
  std::vector<std::string> lines_;  // guarded by mutex_; on screen now
};

}  // namespace demtrack::daemon
