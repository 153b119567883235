// Cost of the DDS output per frame and per station: filling the three
// ROS 2-typed samples (tf, joint_states, DEM frame), and DdsSink::write()
// (fill + serialise + send to a matched reader) paced at 100 Hz and
// 1 kHz, with a reader in another process (forked before any DDS entity,
// loopback domain as the daemon's default) taking everything, as a ROS 2
// node would. Counters: us = mean write() wall time, cpu_percent = CPU
// time of this process (all Cyclone threads) per second of frames.
#include <benchmark/benchmark.h>
#include <signal.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <chrono>
#include <random>
#include <thread>

#include "daemon/outputs/dds/dds_sink.hpp"

#ifdef DEMTRACK_HAVE_CYCLONEDDS
#include <dds/dds.h>

#include "bench/daemon/bench_frame.hpp"
#include "daemon/outputs/dds/dds_domain.hpp"
#include "daemon/outputs/dds/dds_qos.hpp"
#include "daemon/outputs/dds/ros2_frame_messages.hpp"
#include "fusion/dem.hpp"

namespace {

using namespace demtrack;

constexpr std::uint32_t kDomain = 211;

using bench::bench_frame;

std::int64_t clock_ns(clockid_t id) {
  timespec ts{};
  clock_gettime(id, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

// The reader process: takes every sample of the three topics until killed.
[[noreturn]] void reader_process() {
  std::string error;
  const auto domain =
      daemon::DdsDomain::acquire(kDomain, daemon::cyclone_config_xml({}, 10), error);
  if (!domain) std::_Exit(1);
  const dds_entity_t p = dds_create_participant(kDomain, nullptr, nullptr);
  const dds_topic_descriptor_t* types[3] = {&tf2_msgs_msg_dds__TFMessage__desc,
                                            &sensor_msgs_msg_dds__JointState__desc,
                                            &demtrack_msgs_msg_dds__DemFrame__desc};
  const std::string names[3] = {daemon::ros2_tf_topic(), daemon::ros2_joint_states_topic("bench"),
                                daemon::dem_frames_topic("bench")};
  dds_entity_t readers[3];
  for (int i = 0; i < 3; ++i) {
    const dds_entity_t t = dds_create_topic(p, types[i], names[i].c_str(), nullptr, nullptr);
    dds_qos_t* q = daemon::ros2_default_qos();
    readers[i] = dds_create_reader(p, t, q, nullptr);
    dds_delete_qos(q);
  }
  void* samples[16] = {};
  dds_sample_info_t info[16];
  for (;;) {
    for (const dds_entity_t r : readers) {
      const dds_return_t n = dds_take(r, samples, info, 16, 16);
      if (n > 0) dds_return_loan(r, samples, n);
    }
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
}

pid_t reader_pid = 0;

void BM_DdsFill(benchmark::State& state) {
  const auto skeleton = skel::Skeleton::from_measurements({});
  daemon::Ros2FrameMessages m("bench", skeleton);
  const fusion::Frame f = bench_frame(skeleton, 1'000'000'000);
  while (state.KeepRunning()) {
    m.fill(f, 1'700'000'000'000'000'000);
    benchmark::DoNotOptimize(m.tf().transforms._buffer);
  }
}
BENCHMARK(BM_DdsFill);

// range(0): frames per second.
void BM_DdsSinkWrite(benchmark::State& state) {
  const auto skeleton = skel::Skeleton::from_measurements({});
  daemon::DdsOptions o;
  o.station = "bench";
  o.domain = kDomain;
  o.rate_hz = 0;
  std::string error;
  auto sink = daemon::make_dds_sink(o, skeleton, error);
  if (!sink) {
    state.SkipWithError(error.c_str());
    return;
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(500));  // discovery and matching
  const std::int64_t period = 1'000'000'000 / state.range(0);
  std::int64_t next = clock_ns(CLOCK_MONOTONIC);
  std::int64_t write_ns = 0, frames = 0;
  const std::int64_t cpu0 = clock_ns(CLOCK_PROCESS_CPUTIME_ID);
  const std::int64_t wall0 = clock_ns(CLOCK_MONOTONIC);
  while (state.KeepRunning()) {
    next += period;
    const timespec until{static_cast<time_t>(next / 1'000'000'000),
                         static_cast<long>(next % 1'000'000'000)};
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &until, nullptr);
    const std::int64_t t0 = clock_ns(CLOCK_MONOTONIC);
    sink->write(bench_frame(skeleton, t0));
    const std::int64_t t1 = clock_ns(CLOCK_MONOTONIC);
    write_ns += t1 - t0;
    ++frames;
    state.SetIterationTime(static_cast<double>(t1 - t0) * 1e-9);
  }
  const double cpu_s = static_cast<double>(clock_ns(CLOCK_PROCESS_CPUTIME_ID) - cpu0) * 1e-9;
  const double wall_s = static_cast<double>(clock_ns(CLOCK_MONOTONIC) - wall0) * 1e-9;
  const daemon::SinkStats st = sink->stats();
  state.counters["us"] = static_cast<double>(write_ns) * 1e-3 / static_cast<double>(frames);
  state.counters["cpu_percent"] = 100.0 * cpu_s / wall_s;
  state.counters["errors"] = static_cast<double>(st.errors);
  state.SetLabel(std::to_string(state.range(0)) + " Hz, reader in another process");
}
BENCHMARK(BM_DdsSinkWrite)
    ->Arg(100)
    ->Iterations(500)
    ->UseManualTime()
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_DdsSinkWrite)
    ->Arg(1000)
    ->Iterations(3000)
    ->UseManualTime()
    ->Unit(benchmark::kMicrosecond);

}  // namespace

int main(int argc, char** argv) {
  reader_pid = ::fork();  // before any DDS entity exists in this process
  if (reader_pid == 0) reader_process();
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  ::kill(reader_pid, SIGKILL);
  ::waitpid(reader_pid, nullptr, 0);
  return 0;
}

#else

int main() { return 0; }  // built without Cyclone DDS: nothing to measure

#endif
