// The panel below the log: what reaches the terminal, byte for byte, when
// log lines and redraws interleave (the real terminal is in
// status-view-tmux/run.sh).
#include "daemon/process/terminal_panel.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <string>

namespace demtrack::daemon {
namespace {

const std::string kErase2 = "\x1b[2F\x1b[2K\x1b[E\x1b[2K\x1b[E\x1b[2F";

// Both descriptors on one pipe, as stdout and stderr on one terminal.
class TerminalPanelTest : public ::testing::Test {
 protected:
  void SetUp() override { ASSERT_EQ(::pipe(fds_), 0); }
  void TearDown() override {
    ::close(fds_[0]);
    ::close(fds_[1]);
  }
  std::string written() {
    ::close(fds_[1]);
    fds_[1] = ::dup(fds_[0]);  // TearDown closes something valid
    std::string out;
    char buf[4096];
    for (ssize_t n = 0; (n = ::read(fds_[0], buf, sizeof buf)) > 0;) {
      out.append(buf, static_cast<std::size_t>(n));
    }
    return out;
  }
  int fds_[2]{-1, -1};
};

TEST_F(TerminalPanelTest, EraseSequenceMovesUpOverTheRows) {
  EXPECT_EQ(TerminalPanel::erase_sequence(0), "");
  EXPECT_EQ(TerminalPanel::erase_sequence(2), "\x1b[2F\x1b[2K\x1b[E\x1b[2K\x1b[E\x1b[2F");
}

TEST_F(TerminalPanelTest, LogBeforeAnyPanelIsPrintedAsItIs) {
  TerminalPanel panel(fds_[1], fds_[1]);
  panel.log("first line\n");
  EXPECT_EQ(written(), "first line\n");
}

TEST_F(TerminalPanelTest, ALogLineGoesAboveThePanelWhichIsDrawnAgainBelowIt) {
  TerminalPanel panel(fds_[1], fds_[1]);
  panel.draw({"header", "figures"});
  panel.log("SIGHUP: reloading\n");
  panel.draw({"header 2"});
  EXPECT_EQ(written(),
            "header\nfigures\n"        // the first panel
                + kErase2 +            // erased
                "SIGHUP: reloading\n"  // the log line where it was
                "header\nfigures\n"    // drawn again below it
                + kErase2 +            // the next redraw erases it
                "header 2\n");
}

TEST_F(TerminalPanelTest, AnEmptyPanelLeavesTheLogAlone) {
  TerminalPanel panel(fds_[1], fds_[1]);
  panel.draw({"header"});
  panel.draw({});
  panel.log("after\n");
  EXPECT_EQ(written(), "header\n\x1b[1F\x1b[2K\x1b[E\x1b[1Fafter\n");
}

}  // namespace
}  // namespace demtrack::daemon
