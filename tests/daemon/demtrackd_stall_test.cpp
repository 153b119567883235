// The stall drill on the real program: demtrackd runs the simulated
// station with a VMC output, its status socket and systemd's notification
// socket (a socket of this test), and its pipeline thread (dt-pipeline) is
// stopped from outside with ptrace — that thread only, the others run on —
// as a hang or CPU starvation would stop it. While it is stopped the status
// socket still answers and says "stalled" for longer and longer, the
// STATUS= notification says "pipeline stalled", and no WATCHDOG=1 ping
// comes (under systemd's WatchdogSec= the service would be restarted).
// Once it runs again the pings resume and the VMC stream resumes at the
// present: no frame arrives far more behind real time than the others,
// where the daemon used to replay the stalled seconds as a burst; the
// skipped frames are counted as stale.
//
// No timed assertions: the stall lasts until the daemon has said so, and
// the lag bound is half the stall, far from both outcomes.
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <sys/ptrace.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <mutex>
#include <optional>
#include <string>
#include <system_error>
#include <thread>
#include <vector>

#include "daemon/process/service_notify.hpp"
#include "daemon/process/thread_name.hpp"
#include "daemon/status/status_json.hpp"
#include "subprocess_test_support.hpp"
#include "tests/daemon/liblo_osc_reader.hpp"

#ifndef DEMTRACKD_PATH
#error "DEMTRACKD_PATH (the demtrackd binary) comes from tests/daemon/CMakeLists.txt"
#endif

namespace demtrack::daemon {
namespace {

namespace fs = std::filesystem;
using test::monotonic_now_ns;

constexpr std::int64_t kMs = 1'000'000;

// errno's text (std::strerror is not thread-safe).
std::string errno_text() { return std::generic_category().message(errno); }

// Datagrams of one socket with their arrival time, read on a thread.
class DatagramLog {
 public:
  explicit DatagramLog(int fd) : fd_(fd) {
    thread_ = std::thread([this] {
      std::vector<char> buf(65536);
      for (;;) {
        pollfd p{fd_, POLLIN, 0};
        const bool ready = ::poll(&p, 1, 10) > 0;
        if (!ready && done_.load()) return;
        if (!ready) continue;
        const ssize_t n = ::recv(fd_, buf.data(), buf.size(), 0);
        if (n <= 0) continue;
        std::lock_guard lock(mutex_);
        items_.push_back(
            {monotonic_now_ns(), std::string(buf.data(), static_cast<std::size_t>(n))});
      }
    });
  }
  ~DatagramLog() {
    done_.store(true);
    thread_.join();
    ::close(fd_);
  }
  DatagramLog(const DatagramLog&) = delete;
  DatagramLog& operator=(const DatagramLog&) = delete;

  struct Item {
    std::int64_t at_ns;
    std::string bytes;
  };
  std::vector<Item> items() const {
    std::lock_guard lock(mutex_);
    return items_;
  }
  std::size_t count(const std::string& exact) const {
    std::lock_guard lock(mutex_);
    return static_cast<std::size_t>(std::count_if(items_.begin(), items_.end(),
                                                  [&](const Item& i) { return i.bytes == exact; }));
  }
  bool any_containing(const std::string& part, std::int64_t after_ns) const {
    std::lock_guard lock(mutex_);
    return std::any_of(items_.begin(), items_.end(), [&](const Item& i) {
      return i.at_ns >= after_ns && i.bytes.find(part) != std::string::npos;
    });
  }

 private:
  int fd_;
  std::atomic<bool> done_{false};
  mutable std::mutex mutex_;
  std::vector<Item> items_;
  std::thread thread_;
};

int bound_unix_datagram(const std::string& path) {
  const int fd = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::memcpy(addr.sun_path, path.c_str(), std::min(path.size(), sizeof addr.sun_path - 1));
  if (fd < 0 || ::bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) return -1;
  return fd;
}

int bound_udp_loopback(std::uint16_t& port) {
  const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  int big = 16 << 20;
  ::setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &big, sizeof big);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (fd < 0 || ::bind(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0) return -1;
  socklen_t len = sizeof a;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  port = ntohs(a.sin_port);
  return fd;
}

// One status document from the daemon's socket (nullopt when it does not
// answer within a second: a frozen status).
std::optional<StationStatus> read_status(const std::string& path) {
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::memcpy(addr.sun_path, path.c_str(), std::min(path.size(), sizeof addr.sun_path - 1));
  if (fd < 0 || ::connect(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
    if (fd >= 0) ::close(fd);
    return std::nullopt;
  }
  std::string text;
  char buf[8192];
  const std::int64_t end = monotonic_now_ns() + 1000 * kMs;
  for (;;) {
    pollfd p{fd, POLLIN, 0};
    const auto left = static_cast<int>((end - monotonic_now_ns()) / kMs);
    if (left <= 0 || ::poll(&p, 1, left) <= 0) break;
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n <= 0) break;
    text.append(buf, static_cast<std::size_t>(n));
  }
  ::close(fd);
  std::string error;
  return parse_status_json(text, error);
}

// The thread of `pid` named `name`, 0 if none.
pid_t thread_named(pid_t pid, std::string_view name) {
  std::error_code ec;
  for (const auto& e : fs::directory_iterator("/proc/" + std::to_string(pid) + "/task", ec)) {
    std::ifstream comm(e.path() / "comm");
    std::string n;
    std::getline(comm, n);
    if (n == name) return static_cast<pid_t>(std::stol(e.path().filename().string()));
  }
  return 0;
}

// Stops one thread of a child with ptrace (PTRACE_SEIZE + PTRACE_INTERRUPT)
// where it waits on a condition variable (futex FUTEX_WAIT_BITSET): it
// then holds no lock the status needs. Elsewhere it is let go and caught
// again. Resumes it when let go or destroyed.
class StoppedThread {
 public:
  StoppedThread(pid_t pid, pid_t tid) : pid_(pid), tid_(tid) {
    for (int attempt = 0; attempt < 200 && !stopped_; ++attempt) {
      if (::ptrace(PTRACE_SEIZE, tid_, nullptr, nullptr) != 0) {
        error_ = std::string("ptrace(PTRACE_SEIZE): ") + errno_text();
        return;
      }
      int status = 0;
      if (::ptrace(PTRACE_INTERRUPT, tid_, nullptr, nullptr) != 0 ||
          ::waitpid(tid_, &status, __WALL) != tid_) {
        error_ = std::string("ptrace(PTRACE_INTERRUPT): ") + errno_text();
        return;
      }
      if (waiting_on_condition()) {
        stopped_ = true;
        stopped_at_ns_ = monotonic_now_ns();
        return;
      }
      ::ptrace(PTRACE_DETACH, tid_, nullptr, nullptr);
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    if (error_.empty()) error_ = "never caught the thread in a condition-variable wait";
  }
  ~StoppedThread() { resume(); }
  StoppedThread(const StoppedThread&) = delete;
  StoppedThread& operator=(const StoppedThread&) = delete;

  const std::string& error() const { return error_; }
  bool stopped() const { return stopped_; }
  std::int64_t stopped_at_ns() const { return stopped_at_ns_; }
  void resume() {
    if (stopped_) ::ptrace(PTRACE_DETACH, tid_, nullptr, nullptr);
    stopped_ = false;
  }

 private:
  // /proc/PID/task/TID/syscall: "202 0xADDR 0xOP ..." for futex(2).
  bool waiting_on_condition() const {
    std::ifstream f("/proc/" + std::to_string(pid_) + "/task/" + std::to_string(tid_) + "/syscall");
    std::string nr, addr, op;
    f >> nr >> addr >> op;
    constexpr unsigned long kFutexWaitBitset = 9;  // FUTEX_WAIT_BITSET, with flags above 0x7f
    return nr == "202" && (std::stoul(op, nullptr, 16) & 0x7f) == kFutexWaitBitset;
  }

  pid_t pid_;
  pid_t tid_;
  bool stopped_ = false;
  std::int64_t stopped_at_ns_ = 0;
  std::string error_;
};

// (arrival, /VMC/Ext/T) of every VMC frame: the time message closes a frame.
std::vector<std::pair<std::int64_t, double>> vmc_frames(const std::vector<DatagramLog::Item>& d) {
  std::vector<std::pair<std::int64_t, double>> out;
  for (const auto& item : d) {
    const auto r = test::liblo_read(std::span<const std::uint8_t>(
        reinterpret_cast<const std::uint8_t*>(item.bytes.data()), item.bytes.size()));
    if (!r.packet) continue;
    for (const auto& m : r.packet->messages) {
      if (m.address == "/VMC/Ext/T")
        out.emplace_back(item.at_ns, static_cast<double>(std::get<float>(m.args.at(0))));
    }
  }
  return out;
}

template <typename F>
bool eventually(F done, std::int64_t guard_ms = 30'000) {
  const std::int64_t end = monotonic_now_ns() + guard_ms * kMs;
  while (!done()) {
    if (monotonic_now_ns() > end) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return true;
}

TEST(DemtrackdStall, StatusStaysLiveWatchdogStopsAndNoStaleBurstFollows) {
  if (!service_notify_supported()) GTEST_SKIP() << "built without libsystemd";
  const fs::path dir =
      fs::temp_directory_path() / ("demtrackd-stall-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string notify_path = (dir / "notify.sock").string();
  const std::string status_path = (dir / "status.sock").string();
  const int notify_fd = bound_unix_datagram(notify_path);
  ASSERT_GE(notify_fd, 0) << errno_text();
  std::uint16_t vmc_port = 0;
  const int vmc_fd = bound_udp_loopback(vmc_port);
  ASSERT_GE(vmc_fd, 0) << errno_text();
  DatagramLog notes(notify_fd);
  DatagramLog vmc(vmc_fd);

  const std::string config = (dir / "station.toml").string();
  std::ofstream(config) << "[source]\nkind = \"simulated\"\n\n[[output.vmc]]\naddress = "
                           "\"127.0.0.1\"\nport = "
                        << vmc_port << "\nrate_hz = 60\n\n[status]\nsocket = \"" << status_path
                        << "\"\nterminal = false\nrate_hz = 10\n";
  // 200 ms: the pipeline thread pings every 100 ms.
  test::Child daemon({DEMTRACKD_PATH, "-c", config, "--no-status-view", "--log-level", "info"},
                     {"NOTIFY_SOCKET=" + notify_path, "WATCHDOG_USEC=200000"});
  ASSERT_TRUE(daemon.ok()) << daemon.error();
  ASSERT_TRUE(eventually([&] {
    daemon.pump(0);
    return notes.any_containing("READY=1", 0) && !vmc.items().empty();
  })) << daemon.err();
  const pid_t tid = thread_named(daemon.pid(), kPipelineThreadName);
  ASSERT_NE(tid, 0) << "no thread named " << kPipelineThreadName;
  const auto before = read_status(status_path);
  ASSERT_TRUE(before);
  EXPECT_EQ(before->pipeline_state, "running");

  StoppedThread stop(daemon.pid(), tid);
  if (!stop.stopped() && stop.error().find("PTRACE_SEIZE") != std::string::npos)
    GTEST_SKIP() << stop.error() << " (ptrace not permitted here)";
  ASSERT_TRUE(stop.stopped()) << stop.error();

  // Stalled: the status answers, says so, and moves on.
  std::optional<StationStatus> during;
  ASSERT_TRUE(eventually([&] {
    daemon.pump(0);
    during = read_status(status_path);
    return during && during->pipeline_state == "stalled" && during->pipeline_stalled_s > 0.5;
  })) << "the status froze or never said stalled";
  const std::size_t pings_stalled = notes.count("WATCHDOG=1");
  EXPECT_GT(pings_stalled, 0U);
  // The once-a-second STATUS= line says it too.
  ASSERT_TRUE(eventually([&] {
    daemon.pump(0);
    return notes.any_containing("STATUS=pipeline stalled", stop.stopped_at_ns());
  })) << "no STATUS= line about the stall";
  std::optional<StationStatus> later;
  ASSERT_TRUE(eventually([&] {
    daemon.pump(0);
    later = read_status(status_path);
    return later && later->pipeline_stalled_s > 1.5;
  }));
  EXPECT_EQ(later->pipeline_state, "stalled");
  EXPECT_GT(later->now_ns, during->now_ns);
  EXPECT_GT(later->pipeline_stalled_s, during->pipeline_stalled_s);
  // A stopped pipeline thread does not ping: systemd would restart the service.
  EXPECT_EQ(notes.count("WATCHDOG=1"), pings_stalled);

  const std::int64_t stall_ns = monotonic_now_ns() - stop.stopped_at_ns();
  const std::int64_t released_at = monotonic_now_ns();
  stop.resume();
  ASSERT_TRUE(eventually([&] {
    daemon.pump(0);
    const auto s = read_status(status_path);
    return s && s->pipeline_state == "running" && notes.count("WATCHDOG=1") > pings_stalled &&
           !vmc_frames(vmc.items()).empty() && vmc_frames(vmc.items()).back().first > released_at;
  })) << "the pipeline did not come back";
  // A second of stream after the stall.
  ASSERT_TRUE(eventually([&] {
    daemon.pump(0);
    return vmc_frames(vmc.items()).back().first > released_at + 1000 * kMs;
  }));
  const auto after = read_status(status_path);
  ::kill(daemon.pid(), SIGTERM);
  EXPECT_EQ(daemon.wait(), 0) << daemon.err();
  fs::remove_all(dir);

  // Each frame's lag behind real time, relative to the least-delayed
  // frame. A replay of the stalled window would put frames a whole stall
  // behind; the maximum age keeps every one within about 100 ms.
  const auto frames = vmc_frames(vmc.items());
  // Frames from before the stall and from after it, to compare.
  ASSERT_TRUE(std::any_of(frames.begin(), frames.end(),
                          [&](const auto& f) { return f.first < stop.stopped_at_ns(); }));
  ASSERT_TRUE(std::any_of(frames.begin(), frames.end(),
                          [&](const auto& f) { return f.first > released_at; }));
  std::int64_t offset = std::numeric_limits<std::int64_t>::max();
  for (const auto& [at, t] : frames)
    offset = std::min(offset, at - static_cast<std::int64_t>(t * 1e9));
  std::int64_t worst = 0;
  for (const auto& [at, t] : frames)
    worst = std::max(worst, at - static_cast<std::int64_t>(t * 1e9) - offset);
  EXPECT_LT(worst, stall_ns / 2) << "a frame arrived " << worst / kMs << " ms behind after a "
                                 << stall_ns / kMs << " ms stall: stale frames were sent";
  ASSERT_TRUE(after);
  EXPECT_GT(after->stale_frames, 0U) << "the skipped frames were not counted";
  // Every output the station feeds; the live view's entries count messages
  // to its page, which takes the newest frame at its own rate instead.
  for (const auto& o : after->outputs) {
    if (o.name.starts_with("view")) continue;
    EXPECT_EQ(o.stale, after->stale_frames) << o.name;
  }
}

}  // namespace
}  // namespace demtrack::daemon
