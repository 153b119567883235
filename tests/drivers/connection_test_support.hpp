// What the Connection tests share, whatever is under them (the fake
// transport, umockdev, a socketpair, or the real kernel in the VM tier):
// a thread-safe log of a Connection's events, draining its queue, and
// bounded waits. The bounds guard against hangs; they are not timing
// assertions, so they are generous (an emulated guest CPU on a busy host
// can stall for seconds).
#pragma once

#include <algorithm>
#include <chrono>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "drivers/connection.hpp"

namespace demtrack::drivers::test_support {

using namespace std::chrono_literals;

/// Collects a Connection's events (its callback runs on the reader thread).
class EventLog {
 public:
  Connection::EventCallback callback() {
    return [this](const ConnectionEvent& e) {
      std::lock_guard<std::mutex> lock(m_);
      events_.push_back(e);
    };
  }
  std::vector<ConnectionEvent> events() const {
    std::lock_guard<std::mutex> lock(m_);
    return events_;
  }
  bool any(const std::function<bool(const ConnectionEvent&)>& pred) const {
    std::lock_guard<std::mutex> lock(m_);
    return std::any_of(events_.begin(), events_.end(), pred);
  }
  std::size_t count(const std::function<bool(const ConnectionEvent&)>& pred) const {
    std::lock_guard<std::mutex> lock(m_);
    return static_cast<std::size_t>(std::count_if(events_.begin(), events_.end(), pred));
  }
  std::size_t count(TransitionCause cause) const {
    return count([cause](const ConnectionEvent& e) { return e.cause == cause; });
  }
  /// Losses (any cause) so far: transitions into `gone`.
  std::size_t losses() const {
    return count([](const ConnectionEvent& e) { return e.to == ConnectionState::gone; });
  }
  bool saw(TransitionCause cause) const {
    return any([cause](const ConnectionEvent& e) { return e.cause == cause; });
  }
  bool reached(ConnectionState state) const {
    return any([state](const ConnectionEvent& e) { return e.to == state; });
  }
  /// A loss that the Connection attributed to the device's removal.
  bool saw_removal() const {
    return any([](const ConnectionEvent& e) {
      return e.to == ConnectionState::gone && e.cause == TransitionCause::removed;
    });
  }
  std::vector<TransitionCause> causes() const {
    std::lock_guard<std::mutex> lock(m_);
    std::vector<TransitionCause> out;
    for (const auto& e : events_) out.push_back(e.cause);
    return out;
  }
  /// The watchdog fired, the stream recovered after it, and nothing was
  /// taken for a removal: a stall seen as a stall.
  bool stalled_then_recovered() const {
    const auto c = causes();
    const auto w = std::find(c.begin(), c.end(), TransitionCause::watchdog);
    return w != c.end() && std::find(w, c.end(), TransitionCause::recovered) != c.end() &&
           std::count(c.begin(), c.end(), TransitionCause::removed) == 0;
  }
  /// "from->to (cause): detail" lines, for failure messages.
  std::string dump() const {
    std::lock_guard<std::mutex> lock(m_);
    std::string s;
    for (const auto& e : events_) {
      s += std::string(to_string(e.from)) + "->" + std::string(to_string(e.to)) + " (" +
           std::string(to_string(e.cause)) + "): " + e.detail + "\n";
    }
    return s;
  }

 private:
  mutable std::mutex m_;
  std::vector<ConnectionEvent> events_;
};

/// The connection holds an open device (open, streaming or stalled).
inline bool connected(const Connection& c) {
  const ConnectionState s = c.state();
  return s == ConnectionState::open || s == ConnectionState::streaming ||
         s == ConnectionState::stalled;
}

/// Pops up to `n` packets, waiting at most `timeout` overall.
inline std::vector<Packet> drain(Connection& c, std::size_t n,
                                 std::chrono::milliseconds timeout = 20s) {
  std::vector<Packet> out;
  const auto guard = std::chrono::steady_clock::now() + timeout;
  while (out.size() < n && std::chrono::steady_clock::now() < guard) {
    if (auto p = c.queue().pop_for(20ms)) out.push_back(std::move(*p));
  }
  return out;
}

/// Polls `p` every millisecond until it holds (true) or `timeout` passes.
inline bool eventually(const std::function<bool()>& p, std::chrono::milliseconds timeout = 20s) {
  const auto guard = std::chrono::steady_clock::now() + timeout;
  while (!p()) {
    if (std::chrono::steady_clock::now() > guard) return false;
    std::this_thread::sleep_for(1ms);
  }
  return true;
}

/// Options for tests: a named connection with quick back-off and short
/// reads, and the given watchdog.
inline ConnectionOptions quick_options(std::string name, DeviceMatcher matcher,
                                       std::chrono::milliseconds stall_after,
                                       std::chrono::milliseconds backoff_max = 20ms) {
  ConnectionOptions o;
  o.name = std::move(name);
  o.matcher = std::move(matcher);
  o.state.stall_after = stall_after;
  o.state.backoff_initial = 5ms;
  o.state.backoff_max = backoff_max;
  o.read_slice = 5ms;
  return o;
}

}  // namespace demtrack::drivers::test_support
