// The live view's cost (daemon/view/view_server.hpp) with the pipeline at
// 1 kHz: a thread offers a frame every millisecond of real time (as the
// pipeline thread does), the view feeds N WebSocket clients at 60 Hz (raw
// loopback sockets that read and discard, as a browser does), for the
// given seconds. Reported:
//   view_cpu_pct    the view's threads (feed, writers, civetweb), % of one
//                   core: process CPU − the clients' and the offering
//                   thread's own CPU, over wall time (target ≤ 2 %);
//   offer_p50_ns / offer_p99_ns / offer_max_ns   time inside offer_frame()
//                   on the offering thread: what the view adds to the
//                   pipeline's latency;
//   msgs_per_client_s, dropped   messages each client got per second, and
//                   those dropped from the clients' queues.
// BM_ViewEncodeFrame: one frame message's encoding alone.
//
// Arguments: clients, seconds.
#include <arpa/inet.h>
#include <benchmark/benchmark.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "daemon/view/view_messages.hpp"
#include "daemon/view/view_server.hpp"
#include "tests/source_root.hpp"

namespace {

using namespace demtrack;

std::int64_t clock_ns(clockid_t id) {
  timespec ts{};
  clock_gettime(id, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

std::int64_t process_cpu_ns() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return (static_cast<std::int64_t>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) * 1'000'000 +
          u.ru_utime.tv_usec + u.ru_stime.tv_usec) *
         1000;
}

// A frame whose every joint has a pose, a rate and a state, so the message
// is as long as a live one.
fusion::Frame busy_frame(std::int64_t t_ns, std::uint64_t seq) {
  fusion::Frame f;
  f.t_ns = t_ns;
  f.seq = seq;
  for (std::size_t i = 0; i < f.joints.size(); ++i) {
    auto& j = f.joints[i];
    const double a = 0.001 * static_cast<double>(seq) + 0.1 * static_cast<double>(i);
    j.world = dem::from_rotation_translation(
        Eigen::Quaterniond(Eigen::AngleAxisd(a, Eigen::Vector3d(0.3, 0.5, 0.8).normalized())),
        Eigen::Vector3d(0.31 * std::sin(a), 0.17 * std::cos(a), 0.42));
    j.pose.rot = Eigen::Vector3d(0.12 * std::sin(a), -0.34, 0.56 * std::cos(a));
    j.rates.rot = Eigen::Vector3d(1.23 * std::cos(a), 0.45, -2.5);
    j.flags.orientation_valid = true;
    j.flags.source = fusion::PoseSource::interpolated;
  }
  return f;
}

// A WebSocket client on a raw socket that reads everything and counts the
// messages (text frames) it got. Its own CPU time is taken out of the view's.
class DrainingClient {
 public:
  explicit DrainingClient(std::uint16_t port) {
    fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(port);
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (::connect(fd_, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0) return;
    const std::string hello =
        "GET /ws HTTP/1.1\r\nHost: x\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
        "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\r\n";
    (void)::send(fd_, hello.data(), hello.size(), MSG_NOSIGNAL);
    thread_ = std::thread([this] { run(); });
  }
  ~DrainingClient() {
    stop_.store(true);
    if (thread_.joinable()) thread_.join();
    ::close(fd_);
  }
  DrainingClient(const DrainingClient&) = delete;
  DrainingClient& operator=(const DrainingClient&) = delete;
  std::uint64_t messages() const { return messages_.load(); }
  std::int64_t cpu_ns() const { return cpu_ns_.load(); }

 private:
  void run() {
    std::string buf;
    bool upgraded = false;
    char chunk[65536];
    while (!stop_.load()) {
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 20) > 0) {
        const ssize_t n = ::recv(fd_, chunk, sizeof chunk, 0);
        if (n <= 0) break;
        buf.append(chunk, static_cast<std::size_t>(n));
      }
      if (!upgraded) {
        const auto end = buf.find("\r\n\r\n");
        if (end == std::string::npos) continue;
        buf.erase(0, end + 4);
        upgraded = true;
      }
      // Count whole frames (unmasked server frames).
      for (;;) {
        if (buf.size() < 2) break;
        std::uint64_t len = static_cast<unsigned char>(buf[1]) & 0x7F;
        std::size_t head = 2;
        if (len == 126) {
          if (buf.size() < 4) break;
          len = (static_cast<std::uint64_t>(static_cast<unsigned char>(buf[2])) << 8) |
                static_cast<unsigned char>(buf[3]);
          head = 4;
        } else if (len == 127) {
          if (buf.size() < 10) break;
          len = 0;
          for (int i = 0; i < 8; ++i) len = (len << 8) | static_cast<unsigned char>(buf[2 + i]);
          head = 10;
        }
        if (buf.size() < head + len) break;
        if ((static_cast<unsigned char>(buf[0]) & 0x0F) == 1) messages_.fetch_add(1);
        buf.erase(0, head + len);
      }
      cpu_ns_.store(clock_ns(CLOCK_THREAD_CPUTIME_ID));
    }
    cpu_ns_.store(clock_ns(CLOCK_THREAD_CPUTIME_ID));
  }

  int fd_ = -1;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> messages_{0};
  std::atomic<std::int64_t> cpu_ns_{0};
  std::thread thread_;
};

void BM_ViewEncodeFrame(benchmark::State& state) {
  const fusion::Frame f = busy_frame(1'000'000'000, 1);
  std::size_t bytes = 0;
  for (auto _ : state) {
    const std::string m = daemon::encode_frame(f);
    bytes = m.size();
    benchmark::DoNotOptimize(m.data());
  }
  state.counters["bytes"] = static_cast<double>(bytes);
}
BENCHMARK(BM_ViewEncodeFrame);

void BM_ViewAt1kHz(benchmark::State& state) {
  const auto clients = static_cast<std::size_t>(state.range(0));
  const double seconds = static_cast<double>(state.range(1));
  for (auto _ : state) {
    daemon::ViewOptions o;
    o.port = 0;
    o.page_dir = test::source_root() + "/daemon/view/page";
    std::string error;
    auto view = daemon::ViewServer::start(o, "{\"type\":\"scene\"}", {}, error);
    if (!view) {
      state.SkipWithError(error.c_str());
      return;
    }
    std::vector<std::unique_ptr<DrainingClient>> readers;
    for (std::size_t k = 0; k < clients; ++k)
      readers.push_back(std::make_unique<DrainingClient>(view->port()));
    while (view->clients() < clients) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    view->publish_status("{\"frames\":0}");

    std::vector<std::int64_t> offer_ns;
    const auto n = static_cast<std::size_t>(seconds * 1000);
    offer_ns.reserve(n);
    const std::int64_t cpu0 = process_cpu_ns();
    const std::int64_t wall0 = clock_ns(CLOCK_MONOTONIC);
    std::vector<std::uint64_t> got0;
    for (const auto& r : readers) got0.push_back(r->messages());
    const std::int64_t offering_cpu0 = clock_ns(CLOCK_THREAD_CPUTIME_ID);
    std::int64_t offering_inside = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const std::int64_t due = wall0 + static_cast<std::int64_t>(i) * 1'000'000;
      while (clock_ns(CLOCK_MONOTONIC) < due) {
        const std::int64_t left = due - clock_ns(CLOCK_MONOTONIC);
        if (left > 200'000) std::this_thread::sleep_for(std::chrono::nanoseconds(left - 100'000));
      }
      const fusion::Frame f = busy_frame(due, i + 1);
      const std::int64_t t0 = clock_ns(CLOCK_MONOTONIC);
      view->offer_frame(f);
      const std::int64_t dt = clock_ns(CLOCK_MONOTONIC) - t0;
      offer_ns.push_back(dt);
      offering_inside += dt;
    }
    const std::int64_t wall = clock_ns(CLOCK_MONOTONIC) - wall0;
    // The offering thread's own work (building frames, pacing) is not the
    // view's; what it spent inside offer_frame() is.
    const std::int64_t offering_cpu = clock_ns(CLOCK_THREAD_CPUTIME_ID) - offering_cpu0;
    std::int64_t readers_cpu = 0;
    std::uint64_t got = 0;
    for (std::size_t k = 0; k < readers.size(); ++k) {
      readers_cpu += readers[k]->cpu_ns();
      got += readers[k]->messages() - got0[k];
    }
    const std::int64_t cpu = process_cpu_ns() - cpu0;
    const auto statuses = view->status();
    readers.clear();
    view->stop();
    // Readers' CPU is counted from their start: a little of it is before
    // cpu0, so the view's share is if anything over-estimated slightly less
    // than the readers' handshake.
    const double view_cpu =
        static_cast<double>(cpu - readers_cpu - (offering_cpu - offering_inside));
    std::sort(offer_ns.begin(), offer_ns.end());
    state.counters["view_cpu_pct"] = 100.0 * view_cpu / static_cast<double>(wall);
    state.counters["offer_p50_ns"] = static_cast<double>(offer_ns[offer_ns.size() / 2]);
    state.counters["offer_p99_ns"] = static_cast<double>(offer_ns[offer_ns.size() * 99 / 100]);
    state.counters["offer_max_ns"] = static_cast<double>(offer_ns.back());
    state.counters["msgs_per_client_s"] = static_cast<double>(got) / static_cast<double>(clients) /
                                          (static_cast<double>(wall) * 1e-9);
    state.counters["dropped"] = static_cast<double>(statuses.front().dropped);
  }
}
BENCHMARK(BM_ViewAt1kHz)
    ->Args({1, 3})
    ->Args({5, 3})
    ->Iterations(1)
    ->Unit(benchmark::kSecond)
    ->UseRealTime();

}  // namespace
