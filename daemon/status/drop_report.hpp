// The rate-limited log line of what a station lost, with the reason of
// every count: packets the station's packet queue dropped (full),
// packets a device's own read queue dropped (full), packets that came
// after the frame of their time was sent (late), frames too old to send
// (stale), and per output what its queue dropped (full) and what it did
// not send for age (stale). The counters themselves are in the status
// (station_status.hpp); this says what changed since the last line.
//
// Outputs are named by OutputStatus::name, so anything that shows up in
// StationStatus::outputs — a view client too, as an output of its own —
// gets its counts in the line without a change here.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>

#include "daemon/status/station_status.hpp"

namespace demtrack::daemon {

class DropReport {
 public:
  /// At most one line per `period_ns` (CLOCK_MONOTONIC ns, or the
  /// station's virtual clock).
  explicit DropReport(std::int64_t period_ns) : period_ns_(period_ns) {}

  /// The line to log at `now_ns` for status `s`: nullopt when nothing was
  /// lost since the last line, or the last line is younger than the
  /// period (the counts then wait for the next line; none is missed).
  /// `max_age_ns` is output.max_age_ms, for the stale reason's text.
  std::optional<std::string> line(std::int64_t now_ns, const StationStatus& s,
                                  std::int64_t max_age_ns);

 private:
  struct OutputTotals {
    std::uint64_t queue_full = 0;
    std::uint64_t stale = 0;
    bool operator==(const OutputTotals&) const = default;
  };
  struct Totals {
    std::uint64_t queue_full = 0;
    std::uint64_t transport = 0;
    std::uint64_t late = 0;
    std::uint64_t stale = 0;
    std::map<std::string, OutputTotals> outputs;
    bool operator==(const Totals&) const = default;
  };
  static Totals totals_of(const StationStatus& s);

  std::int64_t period_ns_;
  Totals reported_;  // what the last line covered
  std::int64_t next_ns_ = 0;
  bool any_line_ = false;
};

}  // namespace demtrack::daemon
