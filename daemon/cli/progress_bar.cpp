#include "daemon/cli/progress_bar.hpp"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <csignal>
#include <iomanip>
#include <sstream>

namespace demtrack::daemon {

namespace {

constexpr int kWidth = 30;
constexpr auto kRedrawPeriod = std::chrono::milliseconds(250);

// Lock-free, so the handler may store into it.
std::atomic<int> g_signal{0};
static_assert(std::atomic<int>::is_always_lock_free);

extern "C" void on_interrupt(int sig) { g_signal.store(sig); }

}  // namespace

std::string seconds_of(std::int64_t ns) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(1) << static_cast<double>(ns) * 1e-9 << " s";
  return s.str();
}

bool stderr_is_terminal() { return ::isatty(STDERR_FILENO) == 1; }

ProgressBar::ProgressBar(std::ostream& err, std::string label, bool enabled)
    : err_(err), label_(std::move(label)), enabled_(enabled) {}

ProgressBar::~ProgressBar() {
  if (drawn_ && !finished_) err_ << '\n' << std::flush;
}

void ProgressBar::draw(double fraction, std::string_view detail) {
  const double f = std::isfinite(fraction) ? std::clamp(fraction, 0.0, 1.0) : 0.0;
  const int filled = static_cast<int>(f * kWidth);
  err_ << '\r' << label_ << " [" << std::string(static_cast<std::size_t>(filled), '#')
       << std::string(static_cast<std::size_t>(kWidth - filled), '.') << "] "
       << static_cast<int>(std::floor(f * 100)) << "%  " << detail << "\x1b[K" << std::flush;
  drawn_ = true;
}

void ProgressBar::update(double fraction, std::string_view detail) {
  if (!enabled_ || finished_) return;
  const auto now = std::chrono::steady_clock::now();
  if (drawn_ && now - last_ < kRedrawPeriod) return;
  last_ = now;
  draw(fraction, detail);
}

void ProgressBar::finish(double fraction, std::string_view detail) {
  if (!enabled_ || finished_) return;
  draw(fraction, detail);
  err_ << '\n' << std::flush;
  finished_ = true;
}

// NOLINTBEGIN(cppcoreguidelines-pro-type-union-access): sigaction's handler union
InterruptRequest::InterruptRequest() {
  g_signal.store(0);
  struct sigaction sa {};
  sa.sa_handler = on_interrupt;
  sigemptyset(&sa.sa_mask);
  ::sigaction(SIGINT, &sa, nullptr);
  ::sigaction(SIGTERM, &sa, nullptr);
}

InterruptRequest::~InterruptRequest() {
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
}
// NOLINTEND(cppcoreguidelines-pro-type-union-access)

bool InterruptRequest::requested() { return g_signal.load() != 0; }
int InterruptRequest::signal_number() { return g_signal.load(); }

}  // namespace demtrack::daemon
