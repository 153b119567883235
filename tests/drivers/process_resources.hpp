// What a long-running reader must not accumulate: open file descriptors
// and threads of this process, counted from /proc/self/fd and
// /proc/self/task. The hotplug storms compare a count taken while the
// device streams before the storm with one taken in the same phase after
// it: an fd or thread left behind per unplug shows as a difference of one
// per cycle.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <map>
#include <ostream>
#include <string>
#include <system_error>
#include <thread>

namespace demtrack::drivers::test_support {

struct ProcessResources {
  std::size_t fds = 0;          ///< open fds, the testbed's own (harness_fds) not counted
  std::size_t threads = 0;      ///< threads of the process
  std::size_t harness_fds = 0;  ///< the testbed's own fds at the time (not compared)
  bool operator==(const ProcessResources& o) const { return fds == o.fds && threads == o.threads; }
};

inline std::ostream& operator<<(std::ostream& os, const ProcessResources& r) {
  return os << r.fds << " fds, " << r.threads << " threads";
}

/// Counts the testbed's own fds (TransportTestbed::harness_fds).
using HarnessFds = std::function<std::size_t()>;

/// Entries of a /proc directory; 0 when it cannot be read.
inline std::size_t count_entries(const std::string& dir) {
  std::error_code ec;
  std::size_t n = 0;
  for (std::filesystem::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec))
    ++n;
  return n;
}

/// Open fds (the directory iterator's own fd included, in every count
/// alike) and threads of this process, now.
inline ProcessResources process_resources(const HarnessFds& harness = {}) {
  const std::size_t own = harness ? harness() : 0;
  const std::size_t fds = count_entries("/proc/self/fd");
  return {fds >= own ? fds - own : 0, count_entries("/proc/self/task"), own};
}

/// What the open fds point at ("socket:[…]" as "socket", a file by its
/// path), with how many: for the failure message when a count grew.
inline std::map<std::string, std::size_t> open_fd_targets() {
  std::map<std::string, std::size_t> out;
  std::error_code ec;
  for (std::filesystem::directory_iterator it("/proc/self/fd", ec), end; !ec && it != end;
       it.increment(ec)) {
    std::error_code link_ec;
    std::string target = std::filesystem::read_symlink(it->path(), link_ec).string();
    if (link_ec) continue;
    if (const auto colon = target.find(":["); colon != std::string::npos) target.resize(colon);
    ++out[target];
  }
  return out;
}

/// "path ×2, socket ×3" of the targets whose count differs between two
/// open_fd_targets() results (the later count shown).
inline std::string fd_target_changes(const std::map<std::string, std::size_t>& before,
                                     const std::map<std::string, std::size_t>& after) {
  std::string out;
  auto all = before;
  for (const auto& [k, n] : after) all.emplace(k, 0);
  for (const auto& [target, unused] : all) {
    const auto b = before.find(target);
    const auto a = after.find(target);
    const std::size_t nb = b == before.end() ? 0 : b->second;
    const std::size_t na = a == after.end() ? 0 : a->second;
    if (na == nb) continue;
    out +=
        (out.empty() ? "" : ", ") + target + " " + std::to_string(nb) + " -> " + std::to_string(na);
  }
  return out.empty() ? "none" : out;
}

/// Mean time of a hotplug storm cycle's phases, for its printed figures:
/// unplug until the loss is seen, the replug itself, reopen until the
/// first packet.
class StormPhases {
 public:
  void add(std::int64_t unplugged_ns, std::int64_t lost_ns, std::int64_t replugged_ns,
           std::int64_t streaming_ns) {
    loss_ns_ += lost_ns - unplugged_ns;
    replug_ns_ += replugged_ns - lost_ns;
    reopen_ns_ += streaming_ns - replugged_ns;
    ++cycles_;
  }
  /// "unplug→loss 12.3 ms, replug 4.5 ms, reopen→streaming 30.1 ms".
  std::string summary() const {
    const auto ms = [this](std::int64_t ns) {
      char b[32];
      std::snprintf(
          b, sizeof b, "%.1f ms",
          cycles_ == 0 ? 0.0 : static_cast<double>(ns) / 1e6 / static_cast<double>(cycles_));
      return std::string(b);
    };
    return "unplug->loss " + ms(loss_ns_) + ", replug " + ms(replug_ns_) + ", reopen->streaming " +
           ms(reopen_ns_);
  }

 private:
  std::int64_t loss_ns_ = 0;
  std::int64_t replug_ns_ = 0;
  std::int64_t reopen_ns_ = 0;
  std::size_t cycles_ = 0;
};

/// The counts once they stop moving: the same value seen three times in a
/// row, 10 ms apart (a device-side helper thread may still be finishing,
/// a kernel close may still be in flight). After `guard`, the last value.
inline ProcessResources settled_process_resources(
    const HarnessFds& harness = {}, std::chrono::milliseconds guard = std::chrono::seconds(10)) {
  const auto end = std::chrono::steady_clock::now() + guard;
  ProcessResources last = process_resources(harness);
  int same = 1;
  while (same < 3 && std::chrono::steady_clock::now() < end) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    const ProcessResources now = process_resources(harness);
    same = now == last ? same + 1 : 1;
    last = now;
  }
  return last;
}

}  // namespace demtrack::drivers::test_support
