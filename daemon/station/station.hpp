// The running system: one source (simulated trainee, live devices, or a
// recording) → the Pipeline on one pipeline thread → every output's
// SinkRunner, plus the recording and the status snapshot.
//
// Threads: sources deliver packets into one bounded MPSC queue (drop-
// oldest, counted) and device events into an event list; the pipeline
// thread drains both in order, pushes packets into the Pipeline and, when
// the devices are silent, advances the output clock to now − silent
// latency so frames keep coming under the degraded-tracking policy. Each
// frame is copied once and handed to every sink's queue; sinks never
// block the pipeline thread.
//
// Virtual clock (StationOptions::virtual_clock): no threads for the
// source or the pipeline — run_until(t) produces the source's packets up
// to t and processes them on the caller's thread, so tests and
// `demtrack sim` are deterministic and run as fast as the CPU allows.
// Sinks keep their own threads (flush_outputs() waits for them).
//
// Every device state change is logged (spdlog, with slot, device and
// reason) and, when recording, written to /events.
//
// Every drop is counted where it happens and reaches the status (JSON and
// terminal view) and a rate-limited log line with its reason
// (daemon/status/drop_report.hpp, at most every 5 s of the station's
// clock): packets the packet queue dropped (per device: the oldest
// packet's device), packets a live device's own read queue dropped, late
// packets, frames an output's queue dropped, and stale frames —
// in real time a frame more than output.max_age_ms behind the clock is
// handed to no output (each SinkRunner also skips the ones that aged in
// its queue), so after a stall the outputs resume at the present. The
// status is computed on the caller's thread from the last snapshot plus
// live counters, so while the pipeline thread is stalled it still changes
// and says "stalled" with how long.
#pragma once

#include <atomic>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "daemon/config/daemon_config.hpp"
#include "daemon/outputs/dds/station_announcement.hpp"
#include "daemon/outputs/frame_sink.hpp"
#include "daemon/station/device_backends.hpp"
#include "daemon/station/recording_sink.hpp"
#include "daemon/station/sink_runner.hpp"
#include "daemon/station/station_source.hpp"
#include "daemon/status/drop_report.hpp"
#include "daemon/status/station_status.hpp"
#include "devices/pipeline/pipeline.hpp"
#include "drivers/bounded_queue.hpp"

namespace demtrack::sim {
class ReplaySource;
}

namespace demtrack::daemon {

class SimSource;

struct StationOptions {
  bool virtual_clock = false;
  /// Virtual clock: its time at the start, CLOCK_MONOTONIC-like ns (> 0).
  std::int64_t start_ns = 1'000'000'000;
  /// Silent devices: the output clock follows now − this (ns), so packets
  /// still in flight are not late.
  std::int64_t silent_latency_ns = 5'000'000;
  std::int64_t sim_step_ns = 1'000'000;  ///< simulated trainee: advance step
  std::size_t packet_queue_capacity = 8192;
  std::size_t sink_queue_capacity = 256;
  /// > 0: the pipeline thread and every output's thread run under
  /// SCHED_FIFO at this priority (daemon/process/thread_priority.hpp); 0 = normal.
  int realtime_priority = 0;
  /// Build the outputs the configuration lists (vmc, dem_stream, dds).
  bool config_outputs = true;
  /// Open the configured recording (config.recording) at start().
  bool config_recording = true;
  std::string version = "0.1";
  /// Test hook: called on the pipeline thread (realtime only) at the top
  /// of every loop, before it takes packets; a test blocks in it to stall
  /// the pipeline. Empty = none.
  std::function<void()> pipeline_loop_hook;
  /// Liveness (systemd's watchdog, daemon/process/service_notify.hpp): the
  /// pipeline thread calls watchdog_ping from its own loop at least every
  /// watchdog_period_ns (realtime only; 0 or empty = off), so a hung
  /// pipeline, not only a hung process, stops the pings.
  std::int64_t watchdog_period_ns = 0;
  std::function<void()> watchdog_ping;
  /// source = "live": creates the device backend for a transport (tests
  /// inject drivers/fake_transport.hpp); empty = the real hidapi, libusb
  /// and SocketCAN backends (daemon/station/device_backends.hpp).
  BackendFactory backend_factory;
};

class Station {
 public:
  /// Builds the source and the pipeline for `config`. nullptr with
  /// `error` (one line) when the configuration cannot run.
  static std::unique_ptr<Station> create(const DaemonConfig& config, StationOptions options,
                                         std::string& error);
  ~Station();  ///< stop()
  Station(const Station&) = delete;
  Station& operator=(const Station&) = delete;

  /// Extra outputs (tests, commands); before start().
  void add_sink(std::unique_ptr<FrameSink> sink);
  /// A recording of the session (replaces the configured one); before start().
  void set_recording(std::unique_ptr<RecordingSink> recording);
  /// Observer of every frame on the pipeline thread (after the sinks got
  /// it); must be quick. Before start().
  void set_frame_observer(std::function<void(const fusion::Frame&)> observer);

  /// Attaches the devices, writes the recording's header, builds the
  /// configured outputs and (realtime) starts the threads. The configured
  /// recording first recovers what a crash left unfinished; a recording
  /// that cannot be opened or started is logged at error level and shown
  /// in status() (with the OS error), and the session runs unrecorded.
  bool start(std::string& error);
  /// Clean stop: sources stopped, pipeline drained, sinks flushed and
  /// stopped, recording closed. Idempotent.
  void stop();
  /// SIGHUP: rebuilds the outputs and re-reads the calibration file from
  /// `config`; devices stay attached. False with `error` (nothing
  /// changed) when the new outputs cannot be built.
  bool reload(const DaemonConfig& config, std::string& error);

  /// Starts a calibration plan now (pipeline clock); thread-safe.
  void start_calibration(fusion::CalibrationPlan plan);

  /// Virtual clock only: processes everything up to t_ns.
  void run_until(std::int64_t t_ns);
  /// Waits until every sink wrote what it was given, and flushes them.
  void flush_outputs();

  /// The last snapshot (refreshed by the pipeline thread every 100 ms)
  /// with the clock, the drop counters and the pipeline's liveness read
  /// now. Thread-safe; never waits for the pipeline thread.
  StationStatus status() const;
  /// The station's clock: CLOCK_MONOTONIC, or the virtual time.
  std::int64_t now_ns() const;
  std::int64_t start_ns() const { return start_ns_; }
  const skel::Skeleton& skeleton() const { return skeleton_; }
  const PipelineConfig& pipeline_config() const { return pipeline_config_; }
  /// The simulated source (fault injection, truth); nullptr otherwise.
  SimSource* sim_source() { return sim_; }
  /// The pipeline: only while stopped, or in virtual-clock mode between
  /// run_until() calls.
  Pipeline& pipeline() { return *pipeline_; }
  /// The user's calibration, captured from the fuser (calibrate command).
  /// Thread-safe (runs on the pipeline thread).
  template <typename F>
  void with_pipeline(F&& f) {
    std::lock_guard lock(pipeline_mutex_);
    f(*pipeline_);
  }

 private:
  class Inbox;
  struct LatencySample {
    std::int64_t at_ns;
    std::int64_t latency_ns;
  };

  Station(const DaemonConfig& config, StationOptions options);
  void pipeline_thread();
  void drain_events();
  void apply_event(SourceEvent& e);
  void process(Packet& p);
  void on_frame(const fusion::Frame& f);
  void advance_silent(std::int64_t now);
  void refresh_snapshot(std::int64_t now, bool force);
  /// What the DDS outputs announce (daemon/outputs/dds/station_announcement.hpp),
  /// from status(); on a DDS output's thread.
  StationAnnouncement announcement() const;
  bool build_outputs(const DaemonConfig& config, std::vector<std::unique_ptr<SinkRunner>>& out,
                     std::string& error);
  void load_calibration_file(const DaemonConfig& config);
  // The calibration event a replay starts the same plan from.
  void record_calibration_start(std::int64_t t_ns, const fusion::CalibrationPlan& plan);
  /// At start: rebuilds what a crash left unfinished where the recording
  /// goes (station/recording_files.hpp) and logs it.
  void recover_unfinished_recordings(const std::string& configured);
  void log_event(const SourceEvent& e);
  // At most every kDropLogPeriodNs: what was dropped since the last line, and why.
  void log_drops(std::int64_t now, const StationStatus& s);

  DaemonConfig config_;
  StationOptions options_;
  PipelineConfig pipeline_config_;
  skel::Skeleton skeleton_;
  std::unique_ptr<Pipeline> pipeline_;
  std::unique_ptr<StationSource> source_;
  SimSource* sim_ = nullptr;
  std::unique_ptr<Inbox> inbox_;
  std::unique_ptr<RecordingSink> recording_;
  /// Why the configured recording could not be opened ("" = it was, or none).
  std::string recording_failure_;
  std::function<void(const fusion::Frame&)> frame_observer_;
  std::vector<std::unique_ptr<FrameSink>> extra_sinks_;

  mutable std::mutex sinks_mutex_;  // runners_ swap on reload vs status()
  std::vector<std::unique_ptr<SinkRunner>> runners_;

  std::mutex pipeline_mutex_;  // pipeline_ against with_pipeline() / commands
  std::mutex command_mutex_;
  std::vector<fusion::CalibrationPlan> pending_calibrations_;
  std::optional<DaemonConfig> pending_reload_calibration_;

  std::int64_t start_ns_ = 0;
  // Realtime: frames older than this are handed to no output (0 = off).
  std::atomic<std::int64_t> max_age_ns_{0};
  std::atomic<std::uint64_t> stale_frames_{0};
  // The pipeline thread's last time round its loop (CLOCK_MONOTONIC ns).
  std::atomic<std::int64_t> heartbeat_ns_{0};
  std::atomic<std::int64_t> virtual_now_{0};
  std::atomic<bool> running_{false};
  std::atomic<bool> stopping_{false};
  bool stop_requested_ = false;  // stop() ran (owner's thread only)
  bool started_ = false;
  std::thread thread_;

  // Pipeline-thread state.
  /// Tells the outputs the calibration plan's phase when it changed (or
  /// the outputs did); under sinks_mutex_, on the pipeline thread.
  void send_calibration_phase();
  CalibrationPhase calibration_phase_ = CalibrationPhase::running;
  bool phase_sent_ = false;  ///< the runners have calibration_phase_ (sinks_mutex_)
  const Packet* current_packet_ = nullptr;
  std::int64_t last_frame_t_ = 0;
  std::shared_ptr<const fusion::Frame> last_frame_;
  std::int64_t next_snapshot_ns_ = 0;
  std::deque<LatencySample> latencies_;   // last second
  std::deque<std::int64_t> frame_times_;  // handoff times, last second
  struct SlotState {
    std::string state;
    std::string reason;
    std::deque<std::pair<std::int64_t, std::uint64_t>> packet_history;  // (now, packets)
  };
  std::map<std::string, SlotState> slots_;
  static constexpr std::int64_t kDropLogPeriodNs = 5'000'000'000;  // at most one drop line per 5 s
  DropReport drop_report_{kDropLogPeriodNs};  // what the last drop line reported

  mutable std::mutex status_mutex_;
  StationStatus status_;
};

}  // namespace demtrack::daemon
