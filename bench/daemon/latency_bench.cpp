// Added latency from a packet reaching the pipeline to the frame it
// completes leaving the process: the simulated standard station (two
// gloves, six IMUs) played in real time (paced by the packets' own times)
// at 1 kHz output through Pipeline::push → SinkRunner → the native DEM
// stream (every frame, UDP to a loopback port, 11 datagrams a frame),
// timed when its send calls have returned. Reported as p50 / p99 / max in
// µs (target p99 ≤ 200 µs), split into the pipeline (push → offer) and the
// output (offer → sent), plus the CPU time the pipeline thread spent per
// second of stream (with an inline output, its encoding and sends too).
//
// Arguments: seconds of stream, pacing (0: the pushing thread spins until
// each packet's time; 1: it sleeps until then, as a device reader blocked
// in read() does), real-time (0: normal scheduling; 1: the pushing thread
// and the output thread under SCHED_FIFO, as demtrackd
// --realtime-priority runs them), inline (1: the output is written on the
// pipeline thread, as demtrackd does for datagram outputs; 0: on its own
// thread behind the queue, as for the recorder and DDS), dem (1: the DEM
// stream behind the probe; 0: nothing, the probe times the bare hand-over).
// Compare the variants of one run.
#include <arpa/inet.h>
#include <benchmark/benchmark.h>
#include <netinet/in.h>
#include <pthread.h>
#include <sched.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <mutex>
#include <string>
#include <vector>

#include "daemon/config/daemon_config.hpp"
#include "daemon/outputs/dem_stream/dem_stream_sink.hpp"
#include "daemon/outputs/frame_sink.hpp"
#include "daemon/process/thread_priority.hpp"
#include "daemon/station/sim_source.hpp"
#include "daemon/station/sink_runner.hpp"
#include "devices/pipeline/pipeline.hpp"
#include "sim/trainee/simulated_trainee.hpp"

namespace {

using namespace demtrack;

std::int64_t now_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

// Writes each frame through `inner` (a real output) and records, per
// frame, the time its write returned minus the time the packet that
// completed it was handed to the pipeline; and its two parts: in the
// pipeline (push → offer) and the output (offer → sent).
class LatencySink final : public daemon::FrameSink {
 public:
  struct Sample {
    std::int64_t total = 0, pipeline = 0, output = 0;
  };
  LatencySink(std::unique_ptr<daemon::FrameSink> inner, bool never_waits)
      : inner_(std::move(inner)), never_waits_(never_waits) {}
  std::string name() const override { return inner_ ? "latency " + inner_->name() : "latency"; }
  bool never_waits() const override { return never_waits_; }
  void write(const fusion::Frame& f) override {
    if (inner_) inner_->write(f);
    const std::int64_t t = now_ns();
    std::lock_guard lock(mutex_);
    if (f.seq < marks_.size() && marks_[f.seq].pushed > 0) {
      const Mark& m = marks_[f.seq];
      samples_.push_back({t - m.pushed, m.offered - m.pushed, t - m.offered});
    }
  }
  daemon::SinkStats stats() const override {
    return inner_ ? inner_->stats() : daemon::SinkStats{};
  }
  void mark(std::uint64_t seq, std::int64_t pushed, std::int64_t offered) {
    std::lock_guard lock(mutex_);
    if (marks_.size() <= seq) marks_.resize(seq + 1);
    marks_[seq] = {pushed, offered};
  }
  std::vector<Sample> take() {
    std::lock_guard lock(mutex_);
    return std::move(samples_);
  }

 private:
  struct Mark {
    std::int64_t pushed = 0, offered = 0;
  };
  std::unique_ptr<daemon::FrameSink> inner_;
  bool never_waits_;
  std::mutex mutex_;
  std::vector<Mark> marks_;
  std::vector<Sample> samples_;
};

// The DEM stream to a loopback port bound here (and never read: the
// kernel drops what overflows the receive buffer, the sender never waits).
struct DemStreamTarget {
  int fd = -1;
  std::uint16_t port = 0;
  DemStreamTarget() {
    fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t len = sizeof a;
    if (fd >= 0 && ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0 &&
        ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len) == 0)
      port = ntohs(a.sin_port);
  }
  ~DemStreamTarget() {
    if (fd >= 0) ::close(fd);
  }
  DemStreamTarget(const DemStreamTarget&) = delete;
  DemStreamTarget& operator=(const DemStreamTarget&) = delete;
  /// `with_output` false: no output behind the probe (the pipeline and
  /// the hand-over alone).
  std::unique_ptr<LatencySink> sink(const skel::Skeleton& skeleton, bool never_waits,
                                    bool with_output, std::string& error) const {
    if (!with_output) return std::make_unique<LatencySink>(nullptr, never_waits);
    daemon::DemStreamOptions o;
    o.port = port;
    auto inner = daemon::make_dem_stream_sink(o, skeleton, error);
    if (!inner) return nullptr;
    return std::make_unique<LatencySink>(std::move(inner), never_waits);
  }
};

constexpr int kBenchPriority = 20;  // what the shipped systemd unit uses

void sleep_until(std::int64_t t_ns) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(t_ns / 1'000'000'000);
  ts.tv_nsec = static_cast<long>(t_ns % 1'000'000'000);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) != 0) {
  }
}

void BM_PacketToSinkLatency(benchmark::State& state) {
  const double seconds = static_cast<double>(state.range(0));
  const bool sleep_pacing = state.range(1) != 0;
  const int priority = state.range(2) != 0 ? kBenchPriority : 0;
  const bool inline_output = state.range(3) != 0;
  const bool with_output = state.range(4) != 0;
  if (priority > 0) {
    if (auto why = daemon::make_this_thread_realtime(priority)) {
      state.SkipWithError(why->c_str());
      return;
    }
  }
  // Back to normal scheduling when done, for the variants that follow.
  struct NormalAgain {
    ~NormalAgain() {
      sched_param p{};
      pthread_setschedparam(pthread_self(), SCHED_OTHER, &p);
    }
  } normal_again;
  daemon::DaemonConfig config;
  config.simulation.auto_calibrate = false;
  sim::TraineeConfig tc = daemon::resolve_trainee(config, 0);
  sim::SimulatedTrainee trainee(tc);
  std::string error;
  auto pc = daemon::pipeline_config_for(trainee, config, error);
  if (!pc) {
    state.SkipWithError(error.c_str());
    return;
  }
  pc->output_period_ns = 1'000'000;  // 1 kHz output
  std::vector<Packet> packets;
  trainee.advance(static_cast<std::int64_t>(seconds * 1e9), packets);

  const DemStreamTarget target;
  if (target.port == 0) {
    state.SkipWithError("cannot bind a loopback UDP port");
    return;
  }
  std::vector<LatencySink::Sample> all;
  double cpu_per_stream_s = 0;
  for (auto _ : state) {
    auto pipeline = Pipeline::create(*pc, error);
    for (const auto& d : trainee.devices()) pipeline->attach(d.slot, d.device_id);
    auto sink = target.sink(pipeline->fuser().skeleton(), inline_output, with_output, error);
    if (!sink) {
      state.SkipWithError(error.c_str());
      return;
    }
    LatencySink* probe = sink.get();
    daemon::SinkRunner runner(std::move(sink), 256, priority, inline_output);
    const std::int64_t wall0 = now_ns();
    const std::int64_t stream0 = packets.front().t_ns;
    std::uint64_t seq = 0;
    for (const Packet& p : packets) {
      // Pace in real time: the packet "arrives" at its own time.
      if (sleep_pacing) {
        sleep_until(wall0 + (p.t_ns - stream0));
      } else {
        while (now_ns() - wall0 < p.t_ns - stream0) {
        }
      }
      const std::int64_t pushed = now_ns();
      pipeline->push(p, [&](const fusion::Frame& f) {
        auto copy = std::make_shared<fusion::Frame>(f);
        copy->seq = seq;
        probe->mark(seq, pushed, now_ns());
        ++seq;
        runner.offer(std::move(copy));
      });
    }
    runner.stop();
    auto l = probe->take();
    all.insert(all.end(), l.begin(), l.end());
  }
  // CPU of the pipeline path alone (the paced loop busy-waits): the same
  // packets, unpaced, on this thread.
  {
    auto pipeline = Pipeline::create(*pc, error);
    for (const auto& d : trainee.devices()) pipeline->attach(d.slot, d.device_id);
    daemon::SinkRunner runner(
        target.sink(pipeline->fuser().skeleton(), inline_output, with_output, error), 256, 0,
        inline_output);
    timespec c0{}, c1{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &c0);
    for (const Packet& p : packets) {
      pipeline->push(p, [&](const fusion::Frame& f) {
        runner.offer(std::make_shared<const fusion::Frame>(f));
      });
    }
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &c1);
    runner.stop();
    const double cpu = static_cast<double>(c1.tv_sec - c0.tv_sec) +
                       static_cast<double>(c1.tv_nsec - c0.tv_nsec) * 1e-9;
    cpu_per_stream_s = cpu / seconds;
  }
  if (all.empty()) {
    state.SkipWithError("no frames reached the sink");
    return;
  }
  const auto percentiles = [&](const char* name, std::int64_t LatencySink::Sample::*part) {
    std::vector<std::int64_t> v;
    v.reserve(all.size());
    for (const auto& a : all) v.push_back(a.*part);
    std::sort(v.begin(), v.end());
    const auto pct = [&](double q) {
      return static_cast<double>(
                 v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))]) *
             1e-3;
    };
    const std::string n(name);
    state.counters[n + "p50_us"] = pct(0.50);
    state.counters[n + "p99_us"] = pct(0.99);
    if (n.empty()) state.counters["max_us"] = static_cast<double>(v.back()) * 1e-3;
  };
  percentiles("", &LatencySink::Sample::total);
  percentiles("pipe_", &LatencySink::Sample::pipeline);
  percentiles("output_", &LatencySink::Sample::output);
  state.counters["frames"] = static_cast<double>(all.size());
  state.counters["pipeline_cpu_pct"] = 100.0 * cpu_per_stream_s;
}
BENCHMARK(BM_PacketToSinkLatency)
    ->ArgNames({"s", "sleep", "rt", "inline", "dem"})
    ->Args({3, 1, 0, 0, 0})  // no output behind the probe: pipeline + hand-over
    ->Args({3, 1, 0, 1, 0})
    ->Args({3, 1, 0, 0, 1})  // the DEM stream
    ->Args({3, 1, 0, 1, 1})
    ->Args({3, 1, 1, 0, 1})
    ->Args({3, 1, 1, 1, 1})
    ->Args({3, 0, 0, 0, 1})
    ->Args({3, 0, 0, 1, 1})
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);

}  // namespace
