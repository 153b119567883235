#include "daemon/station/live_source.hpp"

#include <spdlog/spdlog.h>

#include <mutex>
#include <optional>
#include <thread>
#include <utility>

#include "daemon/station/permission_hint.hpp"
#include "daemon/station/profile_match.hpp"
#include "drivers/hid_transport.hpp"

namespace demtrack::daemon {

namespace {

constexpr auto kPumpWait = std::chrono::milliseconds(50);  // bounds the pump's stop latency
// While an Xbus start sequence runs or waits for its retry: how often its
// timeouts are checked when the device is quiet (an MTi in config mode).
constexpr auto kSetupPoll = std::chrono::milliseconds(5);
// The setup's view of the slot while it is not attached.
constexpr const char* kConfiguring = "configuring";
constexpr const char* kSetupFailed = "setup_failed";

// [[device]] path: the USB port chain ("1-2.3"), or the node/interface
// the backend opens ("/dev/hidraw3"), for units without a serial.
drivers::Acceptor accept_port(const std::string& p) {
  return drivers::Acceptor(
      [p](const drivers::DeviceInfo& d) { return d.bus_path == p || d.path == p; }, "port=" + p);
}

}  // namespace

// One slot's view of its transport's backend: delegates everything, and
// on open remembers what the connection's event cannot carry — the kind
// of a failure (the permission hint replaces its message) and the HID
// report descriptor of a device that opened. Called on the connection's
// reader thread, which also emits the event that reads it back.
class LiveSource::SlotBackend final : public drivers::DeviceBackend {
 public:
  SlotBackend(std::shared_ptr<drivers::DeviceBackend> inner, std::string slot,
              bool wants_descriptor,
              std::function<std::vector<std::uint8_t>(const drivers::DeviceInfo&)> descriptor)
      : inner_(std::move(inner)),
        slot_(std::move(slot)),
        wants_descriptor_(wants_descriptor),
        descriptor_hook_(std::move(descriptor)) {}

  Transport transport() const override { return inner_->transport(); }
  std::vector<drivers::DeviceInfo> enumerate() override {
    {
      std::lock_guard lock(mutex_);
      last_error_.reset();  // a new attempt: "no device matches" is not the last open's error
    }
    return inner_->enumerate();
  }
  OpenResult open(const drivers::DeviceInfo& device) override {
    OpenResult r = inner_->open(device);
    std::lock_guard lock(mutex_);
    descriptor_.clear();
    if (!r.channel) {
      last_error_ = r.error ? r.error->kind : drivers::ErrorKind::io;
      if (r.error && r.error->kind == drivers::ErrorKind::permission_denied)
        r.error->message = permission_hint(device, slot_);
      return r;
    }
    last_error_.reset();
    if (wants_descriptor_) descriptor_ = read_descriptor(device, *r.channel);
    return r;
  }
  std::uint64_t subscribe_hotplug(HotplugCallback cb) override {
    return inner_->subscribe_hotplug(std::move(cb));
  }
  void unsubscribe_hotplug(std::uint64_t token) override { inner_->unsubscribe_hotplug(token); }

  std::optional<drivers::ErrorKind> last_error() const {
    std::lock_guard lock(mutex_);
    return last_error_;
  }
  std::vector<std::uint8_t> take_descriptor() {
    std::lock_guard lock(mutex_);
    return std::exchange(descriptor_, {});
  }

 private:
  std::vector<std::uint8_t> read_descriptor(const drivers::DeviceInfo& device,
                                            drivers::DeviceChannel& channel) const {
    if (descriptor_hook_) return descriptor_hook_(device);
    if (const auto* hid = dynamic_cast<const drivers::HidChannel*>(&channel)) {
      auto d = hid->report_descriptor();
      if (d.error) spdlog::warn("{}: {}", slot_, d.error->message);
      return std::move(d.bytes);
    }
    return {};
  }

  std::shared_ptr<drivers::DeviceBackend> inner_;
  std::string slot_;
  bool wants_descriptor_;
  std::function<std::vector<std::uint8_t>(const drivers::DeviceInfo&)> descriptor_hook_;
  mutable std::mutex mutex_;
  std::optional<drivers::ErrorKind> last_error_;
  std::vector<std::uint8_t> descriptor_;
};

struct LiveSource::Device {
  std::string slot;
  std::string matcher;
  std::string words;        ///< the match in words (profile_match.hpp)
  std::string unavailable;  ///< why its transport has no backend ("" = it has one)
  std::shared_ptr<SlotBackend> backend;
  std::unique_ptr<drivers::Connection> connection;
  std::thread pump;
  std::atomic<bool> connection_stopped{false};
  /// The Xbus start sequence (slots that need one); used by the pump only.
  std::unique_ptr<XbusDeviceSetup> setup;

  // Shared by the reader thread (event callback) and the pump; events are
  // emitted under it, so attach and detach reach the station in order.
  mutable std::mutex mutex;
  bool attached = false;
  bool permission_logged = false;
  /// Bumped on every open and every loss: a setup outcome of an older
  /// session is stale.
  std::uint64_t session = 0;
  bool session_open = false;
  std::int64_t open_ns = 0;  ///< when the current session's device opened
  std::string open_device_id;
  /// Setup slots while not attached: kConfiguring or kSetupFailed, shown
  /// instead of the connection's "streaming" (its data is not used yet).
  std::string setup_phase;
  std::string setup_state = "idle";  ///< copies for slots()
  XbusDeviceSetup::Counters setup_counters;
};

/// The pump's copy of the session it is setting up.
struct LiveSource::SetupView {
  std::uint64_t session = 0;
  std::int64_t open_ns = 0;
  std::string device_id;
  /// Closed while the setup had not finished: drop what is still queued.
  bool discard = false;
};

std::unique_ptr<LiveSource> LiveSource::create(const std::vector<LiveDeviceConfig>& devices,
                                               const PipelineConfig& pipeline,
                                               LiveSourceOptions options, std::string& error) {
  std::unique_ptr<LiveSource> s(new LiveSource());
  s->options_ = std::move(options);
  std::map<Transport, std::string> problems;
  const auto backends =
      create_backends(needed_transports(pipeline), s->options_.backend_factory, problems);
  for (const auto& cfg : devices) {
    const PipelineDevice* pd = nullptr;
    for (const auto& d : pipeline.devices) {
      if (d.slot == cfg.slot) pd = &d;
    }
    if (pd == nullptr) {
      error = "device '" + cfg.slot + "': no slot in the pipeline configuration";
      return nullptr;
    }
    auto dev = std::make_unique<Device>();
    dev->slot = cfg.slot;
    drivers::DeviceMatcher matcher{acceptor_for(pd->profile.match), 0};
    if (cfg.path) matcher.accept = matcher.accept & accept_port(*cfg.path);
    dev->matcher = matcher.accept.description();
    dev->words = match_in_words(pd->profile, pd->profile.match, cfg.path);
    const Transport t = pd->profile.match.transport;
    const auto b = backends.find(t);
    if (b == backends.end()) {
      const auto why = problems.find(t);
      dev->unavailable = why != problems.end() ? why->second : "no backend";
    } else {
      const bool wants_descriptor = t == Transport::hid && pd->profile.codec == "hid-sensor";
      dev->backend = std::make_shared<SlotBackend>(b->second, cfg.slot, wants_descriptor,
                                                   s->options_.report_descriptor);
      drivers::ConnectionOptions co;
      co.name = cfg.slot;
      co.matcher = std::move(matcher);
      co.state = s->options_.state;
      co.read_slice = s->options_.read_slice;
      co.queue_capacity = s->options_.queue_capacity;
      Device* raw = dev.get();
      LiveSource* self = s.get();
      dev->connection = std::make_unique<drivers::Connection>(
          dev->backend, std::move(co),
          [self, raw](const drivers::ConnectionEvent& ev) { self->on_connection_event(*raw, ev); });
      if (needs_xbus_setup(pd->profile)) {
        drivers::Connection* connection = dev->connection.get();
        dev->setup = std::make_unique<XbusDeviceSetup>(
            pd->profile.xbus->output, pd->profile.xbus->out_endpoint, s->options_.xbus_setup,
            [connection](const drivers::OutMessage& m) { return connection->write(m); });
      }
    }
    s->devices_.push_back(std::move(dev));
  }
  return s;
}

LiveSource::~LiveSource() { stop(); }

void LiveSource::start(SourceOutput& out, std::int64_t /*start_ns*/) {
  if (started_) return;
  started_ = true;
  out_ = &out;
  for (auto& d : devices_) {
    if (!d->connection) {
      SourceEvent e;
      e.slot = d->slot;
      e.state = std::string(to_string(drivers::ConnectionState::stopped));
      e.reason = "not searched: " + d->unavailable;
      e.t_ns = drivers::monotonic_ns();
      e.error = true;
      out.event(std::move(e));
      continue;
    }
    spdlog::info("{}: looking for a {} ({})", d->slot, d->words, d->matcher);
    d->connection->start();
    Device* raw = d.get();
    d->pump = std::thread([this, raw] { pump(*raw); });
  }
}

void LiveSource::stop() {
  if (!started_ || stopping_.exchange(true)) return;
  for (auto& d : devices_) {
    if (!d->connection) continue;
    d->connection->stop();  // joins the reader; its "stopped" event detaches
    d->connection_stopped.store(true);
  }
  for (auto& d : devices_) {
    if (d->pump.joinable()) d->pump.join();
  }
}

void LiveSource::pump(Device& d) {
  auto& queue = d.connection->queue();
  SetupView view;
  bool holding = false;  // the setup owns the device's packets
  while (true) {
    if (d.setup) holding = sync_setup(d, view);
    auto p = queue.pop_for(holding ? kSetupPoll : kPumpWait);
    // The device may have been reopened while the pump waited: the packet
    // that woke it is then the new session's, which the setup must see
    // (it is not data yet) — so look again before deciding.
    if (p && d.setup) holding = sync_setup(d, view);
    if (p && !(holding && setup_consumes(d, view, *p))) out_->packet(std::move(*p));
    // Every turn, not only when idle: an MTi that ignores GoToConfig
    // while streaming keeps the queue busy, and must still time out.
    if (holding) apply_outcome(d, view, d.setup->poll(drivers::monotonic_ns()));
    if (!p && d.connection_stopped.load()) break;
  }
  // What is left of a device that was still being set up is not data.
  while (auto p = queue.try_pop()) {
    if (!holding) out_->packet(std::move(*p));
  }
}

// Follows the reader's sessions: a new open begins the sequence, a loss
// cancels it. True while the setup owns the device's packets: while it
// runs or waits for its retry, and after a loss that interrupted it (what
// is still queued of that session is not data either) until the next open.
bool LiveSource::sync_setup(Device& d, SetupView& v) {
  bool open = false;
  {
    std::lock_guard lock(d.mutex);
    if (d.session == v.session) {
      const auto st = d.setup->state();
      return st == XbusDeviceSetup::State::running || st == XbusDeviceSetup::State::failed ||
             (st == XbusDeviceSetup::State::idle && v.discard);
    }
    v.session = d.session;
    v.open_ns = d.open_ns;
    v.device_id = d.open_device_id;
    open = d.session_open;
  }
  if (!open) {
    const auto st = d.setup->state();
    v.discard = st == XbusDeviceSetup::State::running || st == XbusDeviceSetup::State::failed ||
                (st == XbusDeviceSetup::State::idle && v.discard);
    d.setup->cancel();
    apply_outcome(d, v, {});
    return v.discard;
  }
  v.discard = false;
  apply_outcome(d, v, d.setup->begin(drivers::monotonic_ns()));
  return true;
}

// A packet read while the setup runs: true when the setup consumed it
// (replies, MTData2 of the old configuration, anything from before this
// open), false when it is the first packet to decode.
bool LiveSource::setup_consumes(Device& d, SetupView& v, const Packet& p) {
  // Queued before the current open: the previous session's, not a reply.
  if (p.t_ns < v.open_ns) return true;
  const auto o = d.setup->on_packet(p, drivers::monotonic_ns());
  apply_outcome(d, v, o);
  return o.kind != XbusDeviceSetup::Outcome::Kind::measuring;
}

void LiveSource::apply_outcome(Device& d, const SetupView& v, const XbusDeviceSetup::Outcome& o) {
  using Kind = XbusDeviceSetup::Outcome::Kind;
  std::lock_guard lock(d.mutex);
  d.setup_state = std::string(to_string(d.setup->state()));
  d.setup_counters = d.setup->counters();
  if (o.kind == Kind::none || d.session != v.session || !d.session_open) return;
  SourceEvent e;
  e.slot = d.slot;
  e.device_id = v.device_id;
  e.reason = o.message;
  e.t_ns = drivers::monotonic_ns();
  if (o.kind == Kind::measuring) {
    e.state = std::string(to_string(d.connection->state()));
    e.action = SourceEvent::Action::attach;
    d.attached = true;
    d.setup_phase.clear();
  } else {
    d.setup_phase = kSetupFailed;
    if (!o.report) return;
    e.state = kSetupFailed;
    e.error = true;
  }
  if (out_ != nullptr) out_->event(std::move(e));
}

void LiveSource::on_connection_event(Device& d, const drivers::ConnectionEvent& ev) {
  using drivers::TransitionCause;
  std::lock_guard lock(d.mutex);
  SourceEvent e;
  e.slot = d.slot;
  e.device_id = ev.device_id;
  e.state = std::string(to_string(ev.to));
  e.reason = std::string(to_string(ev.cause));
  if (!ev.detail.empty() && ev.detail != e.reason) e.reason += ": " + ev.detail;
  e.t_ns = ev.t_ns;
  switch (ev.cause) {
    case TransitionCause::opened:
    case TransitionCause::reopened:
      d.permission_logged = false;
      ++d.session;
      d.session_open = true;
      d.open_ns = ev.t_ns;
      d.open_device_id = ev.device_id;
      if (d.setup) {
        // Attached by the pump once the start sequence is done.
        d.setup_phase = kConfiguring;
        e.state = kConfiguring;
        e.reason += "; xbus setup: configuring";
        break;
      }
      e.action = SourceEvent::Action::attach;
      e.report_descriptor = d.backend->take_descriptor();
      d.attached = true;
      break;
    case TransitionCause::removed:
    case TransitionCause::read_failed:
    case TransitionCause::stop:
      ++d.session;
      d.session_open = false;
      d.setup_phase.clear();
      if (d.attached) e.action = SourceEvent::Action::detach;
      d.attached = false;
      break;
    case TransitionCause::open_failed:
      // The device was found but would not open (permission, busy, ...);
      // a missing device is just "searching", said in words.
      if (!d.backend->last_error()) {
        e.reason = "no " + d.words + " found (`demtrack devices` lists what is attached)";
      } else if (const auto kind = d.backend->last_error()) {
        e.error = true;
        if (*kind == drivers::ErrorKind::permission_denied) {
          if (!d.permission_logged) spdlog::error("{}: {}", d.slot, ev.detail);
          d.permission_logged = true;
          e.logged = true;
        }
      }
      break;
    default:
      // first_packet, watchdog, recovered, device_status of a device that
      // is still being set up: its data is not in use, say so.
      if (!d.setup_phase.empty()) e.state = d.setup_phase;
      break;
  }
  if (out_ != nullptr) out_->event(std::move(e));
}

std::vector<LiveSource::SlotView> LiveSource::slots() const {
  std::vector<SlotView> out;
  for (const auto& d : devices_) {
    SlotView v;
    v.slot = d->slot;
    v.matcher = d->matcher;
    v.available = d->connection != nullptr;
    if (d->connection) {
      v.device_id = d->connection->device_id();
      v.stats = d->connection->stats();
    }
    v.needs_setup = d->setup != nullptr;
    {
      std::lock_guard lock(d->mutex);
      v.setup_state = d->setup_state;
      v.setup = d->setup_counters;
    }
    out.push_back(std::move(v));
  }
  return out;
}

}  // namespace demtrack::daemon
