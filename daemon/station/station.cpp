#include "daemon/station/station.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <sstream>
#include <utility>

#include "daemon/config/config_loader.hpp"
#include "daemon/outputs/vmc/vmc_sink.hpp"
#include "daemon/process/thread_name.hpp"
#include "daemon/process/thread_priority.hpp"
#include "daemon/station/calibration_status.hpp"
#include "daemon/station/config_pipeline.hpp"
#include "daemon/station/live_source.hpp"
#include "daemon/station/recording_files.hpp"
#include "daemon/station/replay_station_source.hpp"
#include "daemon/station/sim_source.hpp"
#include "devices/pipeline/calibration_file.hpp"
#include "devices/pipeline/pipeline_config.hpp"
#include "devices/text_file.hpp"
#include "drivers/transport.hpp"
#include "sim/recording/recorded_pipeline.hpp"
#if __has_include("daemon/outputs/dem_stream/dem_stream_sink.hpp")
#include "daemon/outputs/dem_stream/dem_stream_sink.hpp"
#define DEMTRACK_HAVE_DEM_STREAM_SINK 1
#endif
#if __has_include("daemon/outputs/dds/dds_sink.hpp")
#include "daemon/outputs/dds/dds_sink.hpp"
#define DEMTRACK_HAVE_DDS_SINK 1
#endif

namespace demtrack::daemon {

namespace {

constexpr std::int64_t kSecondNs = 1'000'000'000;
constexpr std::int64_t kSnapshotPeriodNs = 100'000'000;  // status refresh
constexpr auto kPopWait = std::chrono::milliseconds(1);  // pipeline thread idle step
// A pipeline thread that has not come round its loop (at most kPopWait
// plus 256 packets' work) for this long is reported as stalled.
constexpr std::int64_t kStallReportNs = 250'000'000;

// The configuration and calibration texts the recording keeps (both were
// read and checked already; a file that changed meanwhile records as "").
std::string read_text(const std::string& path) {
  std::string why;
  return read_text_file(path, kMaxSettingsFileBytes, why).value_or("");
}

std::string base_name(const std::string& path) {
  const auto slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}
}  // namespace

// The MPSC queue between sources and the pipeline thread, plus the event
// list (events are rare and must never be dropped).
class Station::Inbox final : public SourceOutput {
 public:
  explicit Inbox(std::size_t capacity) : packets(capacity) {}
  void packet(Packet&& p) override {
    // The dropped packet says whose it was; the map is touched only then.
    if (auto old = packets.push_evicting(std::move(p))) {
      std::lock_guard lock(drops_mutex);
      ++drops_by_device[old->device_id];
    }
  }
  std::uint64_t drops_of(const std::string& device_id) const {
    std::lock_guard lock(drops_mutex);
    const auto it = drops_by_device.find(device_id);
    return it == drops_by_device.end() ? 0 : it->second;
  }
  void event(SourceEvent&& e) override {
    std::lock_guard lock(mutex);
    events.push_back(std::move(e));
    has_events.store(true, std::memory_order_release);
  }
  std::vector<SourceEvent> take_events() {
    std::lock_guard lock(mutex);
    has_events.store(false, std::memory_order_relaxed);
    return std::exchange(events, {});
  }
  drivers::BoundedQueue<Packet> packets;
  std::mutex mutex;
  std::vector<SourceEvent> events;
  std::atomic<bool> has_events{false};
  mutable std::mutex drops_mutex;
  std::map<std::string, std::uint64_t> drops_by_device;  // queue-full drops per device id
};

Station::Station(const DaemonConfig& config, StationOptions options)
    : config_(config),
      options_(std::move(options)),
      skeleton_(skel::Skeleton::from_measurements(config.user.body)),
      inbox_(std::make_unique<Inbox>(options_.packet_queue_capacity)) {}

Station::~Station() { stop(); }

std::unique_ptr<Station> Station::create(const DaemonConfig& config, StationOptions options,
                                         std::string& error) {
  if (auto why = skel::validate(config.user.body)) {
    error = "user.body: " + *why;
    return nullptr;
  }
  std::unique_ptr<Station> s(new Station(config, std::move(options)));
  s->start_ns_ = s->options_.virtual_clock ? s->options_.start_ns : drivers::monotonic_ns();
  // A virtual clock is never behind itself: its frames are never stale.
  s->max_age_ns_.store(s->options_.virtual_clock ? 0 : config.output_max_age_ns);
  s->virtual_now_.store(s->start_ns_);
  switch (config.source) {
    case SourceKind::simulated: {
      std::unique_ptr<sim::SimulatedTrainee> trainee;
      try {
        trainee = std::make_unique<sim::SimulatedTrainee>(resolve_trainee(config, s->start_ns_));
      } catch (const std::exception& e) {
        error = std::string("simulation: ") + e.what();
        return nullptr;
      }
      auto pc = pipeline_config_for(*trainee, config, error);
      if (!pc) return nullptr;
      s->pipeline_config_ = std::move(*pc);
      auto src = std::make_unique<SimSource>(std::move(trainee), s->options_.sim_step_ns);
      s->sim_ = src.get();
      s->source_ = std::move(src);
      break;
    }
    case SourceKind::live: {
      auto pc = to_pipeline_config(config, error);
      if (!pc) return nullptr;
      s->pipeline_config_ = std::move(*pc);
      LiveSourceOptions lo;
      lo.backend_factory = s->options_.backend_factory;
      auto src = LiveSource::create(config.devices, s->pipeline_config_, std::move(lo), error);
      if (!src) return nullptr;
      s->source_ = std::move(src);
      break;
    }
    case SourceKind::replay: {
      // The recording's own pipeline: its profiles, rates and calibration.
      auto src = ReplayStationSource::open(config.replay, error);
      if (!src) return nullptr;
      s->pipeline_config_ = src->recorded().config;
      src->set_start_ns(s->start_ns_);
      spdlog::info("replay of {}: {} packets, {:.1f} s{}", config.replay.file, src->packets(),
                   static_cast<double>(src->span_ns()) / 1e9,
                   config.replay.loop ? ", looping" : "");
      s->source_ = std::move(src);
      break;
    }
  }
  s->load_calibration_file(config);
  s->pipeline_ = Pipeline::create(s->pipeline_config_, error);
  if (!s->pipeline_) return nullptr;
  for (const auto& d : s->pipeline_config_.devices) s->slots_[d.slot].state = "searching";
  return s;
}

void Station::load_calibration_file(const DaemonConfig& config) {
  if (!config.user.calibration_file) return;
  std::string error;
  auto fuser_config = build_fuser_config(pipeline_config_, error);
  if (!fuser_config) return;  // Pipeline::create reports it
  const auto loaded = load_calibration(*config.user.calibration_file, &fuser_config->imus);
  if (!loaded.calibration) {
    spdlog::warn("calibration file {}: {}", *config.user.calibration_file,
                 loaded.errors.empty() ? std::string("unreadable") : loaded.errors[0].to_string());
    return;
  }
  auto body = body_calibration_for(*loaded.calibration, fuser_config->imus, &error);
  if (!body) {
    spdlog::warn("calibration file {}: {}", *config.user.calibration_file, error);
    return;
  }
  pipeline_config_.body_calibration = *body;
  spdlog::info("calibration loaded from {}", *config.user.calibration_file);
}

void Station::add_sink(std::unique_ptr<FrameSink> sink) {
  if (sink) extra_sinks_.push_back(std::move(sink));
}

void Station::set_recording(std::unique_ptr<RecordingSink> recording) {
  recording_ = std::move(recording);
}

void Station::set_frame_observer(std::function<void(const fusion::Frame&)> observer) {
  frame_observer_ = std::move(observer);
}

StationAnnouncement Station::announcement() const {
  const StationStatus s = status();
  StationAnnouncement a;
  a.user = config_.user.name;
  a.source = s.source;
  a.pipeline_state = s.pipeline_state;
  a.frame_rate_hz = s.frame_rate_hz;
  a.frames = s.frames;
  for (const DeviceStatus& d : s.devices) a.devices.push_back({d.slot, d.state, d.rate_hz});
  for (const OutputStatus& o : s.outputs) a.outputs.push_back(o.name);
  return a;
}

bool Station::build_outputs(const DaemonConfig& config,
                            std::vector<std::unique_ptr<SinkRunner>>& out, std::string& error) {
  std::vector<std::unique_ptr<FrameSink>> sinks;
  for (const auto& o : config.vmc) {
    auto s = make_vmc_sink(o, skeleton_, error);
    if (!s) {
      error.insert(0, "output.vmc " + o.address + ":" + std::to_string(o.port) + ": ");
      return false;
    }
    sinks.push_back(std::move(s));
  }
#ifdef DEMTRACK_HAVE_DEM_STREAM_SINK
  for (const auto& o : config.dem_streams) {
    auto s = make_dem_stream_sink(o, skeleton_, error);
    if (!s) {
      error.insert(0, "output.dem_stream: ");
      return false;
    }
    sinks.push_back(std::move(s));
  }
#else
  if (!config.dem_streams.empty()) spdlog::warn("output.dem_stream: not available in this build");
#endif
#ifdef DEMTRACK_HAVE_DDS_SINK
  for (const auto& o : config.dds) {
    auto s = make_dds_sink(o, skeleton_, error, [this] { return announcement(); });
    if (!s) {
      error.insert(0, "output.dds " + o.station + ": ");
      return false;
    }
    sinks.push_back(std::move(s));
  }
#else
  if (!config.dds.empty()) spdlog::warn("output.dds: not available in this build");
#endif
  for (auto& s : sinks) {
    spdlog::info("output {}", s->name());
    out.push_back(std::make_unique<SinkRunner>(std::move(s), options_.sink_queue_capacity,
                                               options_.realtime_priority));
  }
  const std::int64_t max_age = options_.virtual_clock ? 0 : config.output_max_age_ns;
  for (auto& r : out) r->set_max_age_ns(max_age);
  return true;
}

void Station::recover_unfinished_recordings(const std::string& configured) {
  for (const UnfinishedRecording& u : recover_unfinished(configured, station_name())) {
    if (u.recovered) {
      spdlog::warn(
          "recording: {} ({} bytes) was never finished (the daemon was killed or the power "
          "lost); recovered {} messages in {} chunks to {}, the original kept",
          u.path, u.bytes, u.messages, u.chunks, u.recovered_path);
    } else {
      spdlog::error("recording: {} ({} bytes) was never finished and could not be recovered: {}",
                    u.path, u.bytes, u.error);
    }
  }
}

bool Station::start(std::string& error) {
  if (started_) return true;
  std::vector<std::unique_ptr<SinkRunner>> runners;
  if (options_.config_outputs && !build_outputs(config_, runners, error)) return false;
  for (auto& s : extra_sinks_) {
    runners.push_back(std::make_unique<SinkRunner>(std::move(s), options_.sink_queue_capacity,
                                                   options_.realtime_priority));
    runners.back()->set_max_age_ns(max_age_ns_.load());
  }
  extra_sinks_.clear();

  if (!recording_ && options_.config_recording && config_.recording.enabled) {
    RecordingOptions ro;
    ro.path = config_.recording.path;
    ro.compression = config_.recording.compression;
    ro.record_samples = config_.recording.record_samples;
    ro.record_frames = config_.recording.record_frames;
    recover_unfinished_recordings(ro.path);
    std::string why;
    recording_ = RecordingSink::open(ro, skeleton_, why);
    if (!recording_) {
      // Tracking goes on without a recording; the log and the status say why.
      spdlog::error("recording: {}", why);
      recording_failure_ = why;
    }
  }

  std::map<std::string, std::string> attached;
  for (const auto& [slot, id] : source_->initial_attachments()) {
    if (auto why = pipeline_->attach(slot, id)) {
      error = "slot '" + slot + "': " + *why;
      return false;
    }
    attached[slot] = id;
    SlotState& st = slots_[slot];
    st.state = std::string(source_->kind());
    st.reason = "attached " + id;
    spdlog::info("{} [{}] {} ({})", slot, id, st.state, "attached at start");
  }

  if (recording_) {
    std::map<std::string, std::string> configs, calibrations;
    if (!config_.file.empty()) configs[base_name(config_.file)] = read_text(config_.file);
    if (config_.user.calibration_file) {
      calibrations[base_name(*config_.user.calibration_file)] =
          read_text(*config_.user.calibration_file);
    }
    std::string why;
    if (recording_->write_header(pipeline_config_, attached, configs, calibrations, start_ns_,
                                 why)) {
      pipeline_->set_sample_observer(recording_.get());
      spdlog::info("recording to {}", recording_->path());
    } else {
      // As an open failure: the session runs on, unrecorded, and the
      // recording's status says why (write_header stopped it).
      spdlog::error("recording: {}: {}", recording_->path(), why);
    }
  }

  {
    std::lock_guard lock(sinks_mutex_);
    runners_ = std::move(runners);
    phase_sent_ = false;
  }

  if (config_.source == SourceKind::simulated && config_.simulation.auto_calibrate) {
    // The trainee performs the plan from its start; the pipeline runs it
    // in the same clock (fusion/calibration_procedure.hpp).
    // The plan the trainee performs (daemon/station/sim_source.cpp sets it).
    const fusion::CalibrationPlan plan =
        config_.simulation.trainee.calibration.value_or(fusion::CalibrationPlan::full());
    pipeline_->start_calibration(plan, start_ns_);
    record_calibration_start(start_ns_, plan);
    spdlog::info("calibration started ({} plan, {:.1f} s)", plan.name, plan.duration_s());
  }

  started_ = true;
  heartbeat_ns_.store(drivers::monotonic_ns());
  running_.store(true);
  refresh_snapshot(start_ns_, true);
  if (!options_.virtual_clock) {
    source_->start(*inbox_, start_ns_);
    thread_ = std::thread([this] { pipeline_thread(); });
  }
  return true;
}

void Station::stop() {
  if (!started_ || stop_requested_) return;
  stop_requested_ = true;
  // The source first, while the pipeline thread still runs: what it
  // reports while stopping (devices "stopped") reaches the log, the status
  // and the recording.
  source_->stop();
  stopping_.store(true);
  if (thread_.joinable()) thread_.join();  // drains the inbox before it exits
  if (options_.virtual_clock) {
    drain_events();
    while (auto p = inbox_->packets.try_pop()) process(*p);
  }
  {
    std::lock_guard lock(sinks_mutex_);
    for (auto& r : runners_) r->stop();
  }
  if (recording_) {
    recording_->event(now_ns(), mcap::EventKind::state, "daemon", "stopped");
    recording_->close();
  }
  running_.store(false);
  refresh_snapshot(now_ns(), true);
  spdlog::info("station stopped after {} frames", pipeline_->counters().frames);
}

std::int64_t Station::now_ns() const {
  return options_.virtual_clock ? virtual_now_.load() : drivers::monotonic_ns();
}

void Station::pipeline_thread() {
  name_this_thread(kPipelineThreadName);
  if (options_.realtime_priority > 0) {
    if (auto why = make_this_thread_realtime(options_.realtime_priority))
      spdlog::warn("pipeline thread: {}", *why);
    else
      spdlog::info("pipeline and output threads: SCHED_FIFO priority {}",
                   options_.realtime_priority);
  }
  const bool watchdog = options_.watchdog_period_ns > 0 && options_.watchdog_ping;
  std::int64_t next_ping_ns = 0;
  while (!stopping_.load(std::memory_order_relaxed)) {
    const std::int64_t turn = drivers::monotonic_ns();
    heartbeat_ns_.store(turn, std::memory_order_relaxed);
    if (watchdog && turn >= next_ping_ns) {
      options_.watchdog_ping();
      next_ping_ns = turn + options_.watchdog_period_ns;
    }
    if (options_.pipeline_loop_hook) options_.pipeline_loop_hook();
    auto p = inbox_->packets.pop_for(kPopWait);
    std::lock_guard lock(pipeline_mutex_);
    if (inbox_->has_events.load(std::memory_order_acquire)) drain_events();
    if (p) process(*p);
    // Everything already queued, then the silent-device clock.
    for (int i = 0; i < 256; ++i) {
      auto more = inbox_->packets.try_pop();
      if (!more) break;
      if (inbox_->has_events.load(std::memory_order_acquire)) drain_events();
      process(*more);
    }
    const std::int64_t now = drivers::monotonic_ns();
    advance_silent(now);
    refresh_snapshot(now, false);
  }
  // Clean stop: whatever the sources delivered before they stopped.
  std::lock_guard lock(pipeline_mutex_);
  drain_events();
  while (auto p = inbox_->packets.try_pop()) process(*p);
}

void Station::run_until(std::int64_t t_ns) {
  if (!options_.virtual_clock || !started_) return;
  // Steps of sim_step_ns, as the realtime source would deliver them.
  std::int64_t t = virtual_now_.load();
  while (t < t_ns) {
    t = std::min(t + options_.sim_step_ns, t_ns);
    virtual_now_.store(t);
    source_->produce_until(t, *inbox_);
    std::lock_guard lock(pipeline_mutex_);
    drain_events();
    while (auto p = inbox_->packets.try_pop()) process(*p);
    advance_silent(t);
    refresh_snapshot(t, false);
  }
}

void Station::advance_silent(std::int64_t now) {
  {
    std::lock_guard lock(command_mutex_);
    for (auto& plan : pending_calibrations_) {
      spdlog::info("calibration started ({} plan, {} steps, {:.1f} s)",
                   plan.name.empty() ? "unnamed" : plan.name, plan.steps.size(), plan.duration_s());
      record_calibration_start(now, plan);
      pipeline_->start_calibration(std::move(plan), now);
    }
    pending_calibrations_.clear();
  }
  current_packet_ = nullptr;
  pipeline_->advance_to(now - options_.silent_latency_ns,
                        [this](const fusion::Frame& f) { on_frame(f); });
}

void Station::drain_events() {
  for (SourceEvent& e : inbox_->take_events()) apply_event(e);
}

void Station::apply_event(SourceEvent& e) {
  if (e.calibration) {
    spdlog::info("calibration started ({} plan, {} steps, {:.1f} s): {}", e.calibration->name,
                 e.calibration->steps.size(), e.calibration->duration_s(), e.reason);
    record_calibration_start(e.t_ns, *e.calibration);
    pipeline_->start_calibration(std::move(*e.calibration), e.t_ns);
    return;
  }
  if (e.action == SourceEvent::Action::attach) {
    auto why = e.report_descriptor.empty()
                   ? pipeline_->attach(e.slot, e.device_id)
                   : pipeline_->attach(e.slot, e.device_id, std::move(e.report_descriptor));
    if (why) {
      e.error = true;
      e.reason += "; attach failed: " + *why;
    }
  } else if (e.action == SourceEvent::Action::detach) {
    pipeline_->detach(e.device_id);
  }
  SlotState& st = slots_[e.slot];
  if (!e.state.empty()) st.state = e.state;
  st.reason = e.reason;
  if (!e.logged) log_event(e);
  if (recording_) {
    recording_->event(e.t_ns, e.error ? mcap::EventKind::error : mcap::EventKind::state, e.slot,
                      e.device_id + " " + e.state + ": " + e.reason);
  }
}

void Station::record_calibration_start(std::int64_t t_ns, const fusion::CalibrationPlan& plan) {
  if (!recording_) return;
  if (const auto message = sim::calibration_event_message(plan)) {
    recording_->event(t_ns, mcap::EventKind::state, std::string(sim::kCalibrationEventSource),
                      *message);
  } else {
    spdlog::warn(
        "recording: a calibration plan without a known name is not recorded; a replay "
        "will not run it");
  }
}

void Station::log_event(const SourceEvent& e) {
  if (e.error) {
    spdlog::warn("{} [{}] {}: {}", e.slot, e.device_id, e.state, e.reason);
  } else {
    spdlog::info("{} [{}] {}: {}", e.slot, e.device_id, e.state, e.reason);
  }
}

void Station::process(Packet& p) {
  if (recording_) recording_->packet(p);
  current_packet_ = &p;
  pipeline_->push(p, [this](const fusion::Frame& f) { on_frame(f); });
  current_packet_ = nullptr;
}

void Station::on_frame(const fusion::Frame& f) {
  auto shared = std::make_shared<const fusion::Frame>(f);
  const std::int64_t now = now_ns();
  // Behind real time by more than the maximum age (the pipeline stalled,
  // or is catching up on a backlog): no output gets it. The recording
  // still does: it keeps what happened, not what the Agent saw.
  const std::int64_t max_age = max_age_ns_.load(std::memory_order_relaxed);
  const bool stale = max_age > 0 && now - f.t_ns > max_age;
  if (stale) stale_frames_.fetch_add(1, std::memory_order_relaxed);
  {
    std::lock_guard lock(sinks_mutex_);
    send_calibration_phase();
    for (auto& r : runners_) {
      if (stale)
        r->note_stale();
      else
        r->offer(shared);
    }
  }
  if (current_packet_ != nullptr && !options_.virtual_clock) {
    latencies_.push_back({now, now - current_packet_->t_ns});
  }
  frame_times_.push_back(now);
  if (recording_) recording_->frame(shared);
  last_frame_ = std::move(shared);
  if (frame_observer_) frame_observer_(f);
}

void Station::send_calibration_phase() {
  const fusion::CalibrationProcedure* c = pipeline_->calibration();
  if (c == nullptr) return;  // no plan has run: the outputs keep their own default
  CalibrationPhase phase = CalibrationPhase::running;
  if (c->status() == fusion::CalibrationStatus::done) phase = CalibrationPhase::done;
  if (c->status() == fusion::CalibrationStatus::failed) phase = CalibrationPhase::failed;
  if (phase_sent_ && phase == calibration_phase_) return;
  calibration_phase_ = phase;
  phase_sent_ = true;
  for (auto& r : runners_) r->set_calibration_phase(phase);
}

void Station::refresh_snapshot(std::int64_t now, bool force) {
  if (!force && now < next_snapshot_ns_) return;
  next_snapshot_ns_ = now + kSnapshotPeriodNs;
  while (!latencies_.empty() && latencies_.front().at_ns < now - kSecondNs) latencies_.pop_front();
  while (!frame_times_.empty() && frame_times_.front() < now - kSecondNs) frame_times_.pop_front();

  StationStatus s;
  s.version = options_.version;
  s.config_file = config_.file;
  s.source = std::string(to_string(config_.source));
  s.now_ns = now;
  s.uptime_s = static_cast<double>(now - start_ns_) * 1e-9;
  s.output_rate_hz = 1e9 / static_cast<double>(pipeline_config_.output_period_ns);
  s.frames = pipeline_->counters().frames;
  const double window_s = std::min(1.0, std::max(1e-3, s.uptime_s));
  s.frame_rate_hz = static_cast<double>(frame_times_.size()) / window_s;
  if (!latencies_.empty()) {
    std::vector<std::int64_t> l;
    l.reserve(latencies_.size());
    for (const auto& x : latencies_) l.push_back(x.latency_ns);
    std::sort(l.begin(), l.end());
    s.pipeline_latency_p50_us = static_cast<double>(l[l.size() / 2]) * 1e-3;
    s.pipeline_latency_p99_us = static_cast<double>(l[(l.size() * 99) / 100]) * 1e-3;
  }
  s.packet_queue_capacity = inbox_->packets.capacity();
  s.packet_queue_dropped = inbox_->packets.dropped();
  s.late_packets = pipeline_->counters().late_packets;
  s.stale_frames = stale_frames_.load();
  // A live device's own read queue (drivers::Connection) drops too.
  std::map<std::string, std::uint64_t> transport_drops;
  if (const auto* live = dynamic_cast<const LiveSource*>(source_.get())) {
    for (const auto& v : live->slots()) transport_drops[v.slot] = v.stats.drops;
  }
  for (const PipelineDeviceStatus& d : pipeline_->devices()) {
    DeviceStatus ds;
    ds.slot = d.slot;
    ds.device_id = d.device_id;
    ds.codec = d.codec;
    for (const auto& pd : pipeline_config_.devices) {
      if (pd.slot == d.slot) ds.profile = pd.profile.name;
    }
    SlotState& st = slots_[d.slot];
    ds.state = st.state;
    ds.reason = st.reason;
    ds.packets = d.packets;
    ds.late_packets = d.late_packets;
    if (!d.device_id.empty()) ds.drops_queue_full = inbox_->drops_of(d.device_id);
    if (const auto t = transport_drops.find(d.slot); t != transport_drops.end())
      ds.drops_transport = t->second;
    ds.drops = ds.drops_queue_full + ds.drops_transport;
    ds.decode_errors = d.errors.total();
    ds.last_error = d.errors.last_message();
    auto& h = st.packet_history;
    h.emplace_back(now, d.packets);
    while (h.size() > 1 && h.front().first < now - kSecondNs) h.pop_front();
    if (h.size() > 1 && h.back().first > h.front().first) {
      ds.rate_hz = static_cast<double>(h.back().second - h.front().second) * 1e9 /
                   static_cast<double>(h.back().first - h.front().first);
    }
    // A simulated device that went quiet shows it (unplug/stall injection).
    if (config_.source == SourceKind::simulated && d.last_packet_ns != 0 &&
        now - d.last_packet_ns > 500'000'000) {
      ds.state = "stalled";
    }
    s.devices.push_back(std::move(ds));
  }
  if (last_frame_) {
    for (std::size_t j = 0; j < skel::kJointCount; ++j) {
      const auto side = skeleton_.info(static_cast<skel::JointIndex>(j)).side;
      if (!side) continue;
      SideStatus& ss = s.sides[static_cast<std::size_t>(*side)];
      ++ss.joints_total;
      const auto& fl = last_frame_->joints[j].flags;
      if (fl.orientation_valid) ++ss.joints_valid;
      if (fl.orientation_tracked) ++ss.joints_tracked;
    }
  }
  {
    std::lock_guard lock(sinks_mutex_);
    for (const auto& r : runners_) s.outputs.push_back(r->status());
  }
  if (recording_) {
    s.recording = recording_->status();
  } else if (!recording_failure_.empty()) {
    s.recording.path = config_.recording.path;
    s.recording.error = recording_failure_;
  }
  s.calibration = calibration_status(*pipeline_, now);
  log_drops(now, s);
  std::lock_guard lock(status_mutex_);
  status_ = std::move(s);
}

void Station::log_drops(std::int64_t now, const StationStatus& s) {
  if (auto line = drop_report_.line(now, s, max_age_ns_.load())) spdlog::warn("{}", *line);
}

StationStatus Station::status() const {
  StationStatus s;
  {
    std::lock_guard lock(status_mutex_);
    s = status_;
  }
  if (options_.virtual_clock || !running_.load()) return s;
  // Read now, not at the last snapshot: they change while the pipeline
  // thread is stuck.
  const std::int64_t now = drivers::monotonic_ns();
  s.now_ns = now;
  s.uptime_s = static_cast<double>(now - start_ns_) * 1e-9;
  s.packet_queue_dropped = inbox_->packets.dropped();
  s.stale_frames = stale_frames_.load();
  for (auto& d : s.devices) {
    if (d.device_id.empty()) continue;
    d.drops_queue_full = inbox_->drops_of(d.device_id);
    d.drops = d.drops_queue_full + d.drops_transport;
  }
  const std::int64_t since = now - heartbeat_ns_.load();
  if (since > kStallReportNs) {
    s.pipeline_state = "stalled";
    s.pipeline_stalled_s = static_cast<double>(since) * 1e-9;
  }
  return s;
}

void Station::start_calibration(fusion::CalibrationPlan plan) {
  std::lock_guard lock(command_mutex_);
  pending_calibrations_.push_back(std::move(plan));
}

void Station::flush_outputs() {
  std::vector<SinkRunner*> runners;
  {
    std::lock_guard lock(sinks_mutex_);
    for (auto& r : runners_) runners.push_back(r.get());
  }
  for (SinkRunner* r : runners) r->flush();
}

bool Station::reload(const DaemonConfig& config, std::string& error) {
  std::vector<std::unique_ptr<SinkRunner>> runners;
  if (!build_outputs(config, runners, error)) return false;
  std::vector<std::unique_ptr<SinkRunner>> old;
  {
    std::lock_guard lock(sinks_mutex_);
    old = std::exchange(runners_, std::move(runners));
    phase_sent_ = false;  // the new outputs learn the phase with the next frame
  }
  for (auto& r : old) r->stop();  // flushed; frames offered later go to the new ones
  if (config.user.calibration_file) {
    std::string why;
    auto fuser_config = build_fuser_config(pipeline_config_, why);
    const auto loaded = fuser_config
                            ? load_calibration(*config.user.calibration_file, &fuser_config->imus)
                            : CalibrationLoadResult{};
    if (loaded.calibration) {
      std::lock_guard lock(pipeline_mutex_);
      if (auto problem = apply_calibration(*loaded.calibration, pipeline_->fuser())) {
        spdlog::warn("reload: calibration {}: {}", *config.user.calibration_file, *problem);
      } else {
        spdlog::info("reload: calibration re-read from {}", *config.user.calibration_file);
      }
    } else {
      spdlog::warn("reload: calibration {}: {}", *config.user.calibration_file,
                   loaded.errors.empty() ? why : loaded.errors[0].to_string());
    }
  }
  config_.vmc = config.vmc;
  config_.output_max_age_ns = config.output_max_age_ns;
  if (!options_.virtual_clock) max_age_ns_.store(config.output_max_age_ns);
  config_.dem_streams = config.dem_streams;
  config_.dds = config.dds;
  config_.user.calibration_file = config.user.calibration_file;
  if (recording_) recording_->event(now_ns(), mcap::EventKind::state, "daemon", "reloaded");
  spdlog::info("reloaded: {} outputs",
               config.vmc.size() + config.dem_streams.size() + config.dds.size());
  return true;
}

}  // namespace demtrack::daemon
