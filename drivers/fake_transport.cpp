#include "drivers/fake_transport.hpp"

#include <algorithm>
#include <cerrno>

namespace demtrack::drivers {

struct FakeBackend::Device {
  FakeDeviceSpec spec;
  bool present = true;
  bool manual_stall = false;
  std::int64_t replug_at_ns = 0;  // 0: no timed replug pending
  std::int64_t stall_until_ns = 0;
  std::deque<ErrorKind> corrupt;
  std::uint32_t fail_opens = 0;
  std::uint64_t produced = 0;
  std::size_t script_pos = 0;
  std::uint64_t opens = 0;
  std::uint64_t generation = 0;  // bumped on unplug: older channels see "gone"
  std::int64_t next_due_ns = 0;
  std::vector<OutMessage> written;
  std::deque<std::vector<std::uint8_t>> replies;  // from spec.on_write, read before the stream
  std::condition_variable changed;
};

namespace {

PacketKind default_kind(Transport t) {
  switch (t) {
    case Transport::hid: return PacketKind::hid_input;
    case Transport::usb: return PacketKind::usb_in;
    case Transport::can: return PacketKind::can;
  }
  return PacketKind::hid_input;
}

std::vector<std::uint8_t> default_payload(std::uint64_t n) {
  std::vector<std::uint8_t> b(8);
  for (int i = 0; i < 8; ++i)
    b[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(n >> (8 * i));
  return b;
}

// Timed replug, evaluated lazily by whoever looks at the device next.
void apply_timers(FakeBackend::Device& d, std::int64_t now) {
  if (!d.present && d.replug_at_ns != 0 && now >= d.replug_at_ns) {
    d.present = true;
    d.replug_at_ns = 0;
  }
}

class FakeChannel final : public DeviceChannel {
 public:
  FakeChannel(std::shared_ptr<FakeBackend::Device> dev, std::mutex& m, std::uint64_t gen)
      : dev_(std::move(dev)), mutex_(m), gen_(gen), info_(dev_->spec.info) {}

  const DeviceInfo& info() const override { return info_; }

  bool present() const override {
    std::lock_guard lock(mutex_);
    apply_timers(*dev_, monotonic_ns());
    return dev_->present && dev_->generation == gen_;
  }

  ReadResult read(std::chrono::nanoseconds timeout) override {
    const std::int64_t deadline = monotonic_ns() + timeout.count();
    std::unique_lock lock(mutex_);
    for (;;) {
      const std::int64_t now = monotonic_ns();
      auto& d = *dev_;
      if (!d.present || d.generation != gen_) {
        ReadResult r;
        r.status = ReadStatus::gone;
        r.error = TransportError{ErrorKind::missing, 0, info_.id + ": fake device unplugged"};
        return r;
      }
      if (!d.corrupt.empty()) {
        ReadResult r;
        r.status = ReadStatus::error;
        const ErrorKind k = d.corrupt.front();
        d.corrupt.pop_front();
        r.error = TransportError{k, 0, info_.id + ": injected " + std::string(to_string(k))};
        return r;
      }
      // Script actions fire when the device has produced `at_packet` packets.
      const auto& script = d.spec.script;
      if (d.script_pos < script.size() && script[d.script_pos].at_packet <= d.produced) {
        const FakeAction a = script[d.script_pos++];
        switch (a.kind) {
          case FakeAction::Kind::unplug:
            d.present = false;
            ++d.generation;
            d.replug_at_ns = a.duration.count() > 0 ? now + a.duration.count() : 0;
            break;
          case FakeAction::Kind::stall: d.stall_until_ns = now + a.duration.count(); break;
          case FakeAction::Kind::corrupt: d.corrupt.push_back(a.error_kind); break;
          case FakeAction::Kind::fail_open: d.fail_opens += a.count; break;
        }
        continue;
      }
      if (!d.replies.empty()) {
        ReadResult r;
        r.status = ReadStatus::packet;
        r.packet.transport = info_.transport;
        r.packet.kind = default_kind(info_.transport);
        r.packet.t_ns = now;
        r.packet.bytes = std::move(d.replies.front());
        d.replies.pop_front();
        return r;
      }
      std::int64_t wake = deadline;
      const bool limited = d.spec.limit != 0 && d.produced >= d.spec.limit;
      const bool quiet = d.spec.streaming && !d.spec.streaming();
      if (d.manual_stall || limited || quiet) {
        // wait for a change or the deadline
      } else if (now < d.stall_until_ns) {
        wake = std::min(wake, d.stall_until_ns);
      } else if (now >= d.next_due_ns) {
        ReadResult r;
        r.status = ReadStatus::packet;
        r.packet.transport = info_.transport;
        r.packet.kind = default_kind(info_.transport);
        r.packet.t_ns = now;
        r.packet.bytes = d.spec.payload ? d.spec.payload(d.produced) : default_payload(d.produced);
        ++d.produced;
        const std::int64_t period = d.spec.period.count();
        d.next_due_ns += period;
        // After a stall, resume at the period instead of bursting the backlog.
        if (d.next_due_ns < now - period) d.next_due_ns = now + period;
        return r;
      } else {
        wake = std::min(wake, d.next_due_ns);
      }
      if (now >= deadline) return ReadResult{};
      d.changed.wait_for(lock, std::chrono::nanoseconds(std::max<std::int64_t>(wake - now, 0)));
    }
  }

  WriteResult write(const OutMessage& msg) override {
    std::lock_guard lock(mutex_);
    WriteResult r;
    if (!dev_->present || dev_->generation != gen_) {
      r.error = TransportError{ErrorKind::missing, 0, info_.id + ": fake device unplugged"};
      return r;
    }
    dev_->written.push_back(msg);
    r.transferred = msg.data.size();
    if (dev_->spec.on_write) {
      for (auto& chunk : dev_->spec.on_write(msg)) dev_->replies.push_back(std::move(chunk));
      dev_->changed.notify_all();
    }
    return r;
  }

 private:
  std::shared_ptr<FakeBackend::Device> dev_;
  std::mutex& mutex_;
  std::uint64_t gen_;
  DeviceInfo info_;
};

}  // namespace

std::vector<DeviceInfo> FakeBackend::enumerate() {
  std::lock_guard lock(mutex_);
  const auto now = monotonic_ns();
  std::vector<DeviceInfo> out;
  for (auto& [id, d] : devices_) {
    apply_timers(*d, now);
    if (d->present) out.push_back(d->spec.info);
  }
  return out;
}

DeviceBackend::OpenResult FakeBackend::open(const DeviceInfo& device) {
  std::lock_guard lock(mutex_);
  OpenResult r;
  auto it = devices_.find(device.id);
  if (it == devices_.end()) {
    r.error = TransportError{ErrorKind::missing, ENODEV, device.id + ": no such fake device"};
    return r;
  }
  auto& d = *it->second;
  apply_timers(d, monotonic_ns());
  if (!d.present) {
    r.error = TransportError{ErrorKind::missing, ENODEV, device.id + ": fake device unplugged"};
    return r;
  }
  if (d.fail_opens > 0) {
    --d.fail_opens;
    r.error = TransportError{ErrorKind::busy, 0, device.id + ": injected open failure"};
    return r;
  }
  ++d.opens;
  d.replies.clear();  // answers to an earlier channel's writes
  d.next_due_ns = monotonic_ns();
  r.channel = std::make_unique<FakeChannel>(it->second, mutex_, d.generation);
  return r;
}

std::uint64_t FakeBackend::subscribe_hotplug(HotplugCallback cb) {
  std::lock_guard lock(mutex_);
  listeners_[next_token_] = std::move(cb);
  return next_token_++;
}

void FakeBackend::unsubscribe_hotplug(std::uint64_t token) {
  std::lock_guard lock(mutex_);
  listeners_.erase(token);
}

void FakeBackend::notify() {
  std::vector<HotplugCallback> cbs;
  {
    std::lock_guard lock(mutex_);
    for (auto& [t, cb] : listeners_) cbs.push_back(cb);
  }
  for (auto& cb : cbs) cb();
}

std::string FakeBackend::add(FakeDeviceSpec spec) {
  spec.info.transport = transport_;
  if (spec.info.id.empty()) make_device_id(spec.info);
  std::stable_sort(
      spec.script.begin(), spec.script.end(),
      [](const FakeAction& a, const FakeAction& b) { return a.at_packet < b.at_packet; });
  const std::string id = spec.info.id;
  {
    std::lock_guard lock(mutex_);
    auto d = std::make_shared<Device>();
    d->spec = std::move(spec);
    devices_[id] = std::move(d);
  }
  notify();
  return id;
}

void FakeBackend::unplug(const std::string& id) {
  {
    std::lock_guard lock(mutex_);
    auto it = devices_.find(id);
    if (it == devices_.end()) return;
    it->second->present = false;
    it->second->replug_at_ns = 0;
    ++it->second->generation;
    it->second->changed.notify_all();
  }
  notify();
}

void FakeBackend::replug(const std::string& id) {
  {
    std::lock_guard lock(mutex_);
    auto it = devices_.find(id);
    if (it == devices_.end()) return;
    it->second->present = true;
    it->second->replug_at_ns = 0;
  }
  notify();
}

void FakeBackend::stall(const std::string& id, bool stalled) {
  std::lock_guard lock(mutex_);
  auto it = devices_.find(id);
  if (it == devices_.end()) return;
  it->second->manual_stall = stalled;
  it->second->changed.notify_all();
}

void FakeBackend::corrupt_next(const std::string& id, ErrorKind kind) {
  std::lock_guard lock(mutex_);
  auto it = devices_.find(id);
  if (it == devices_.end()) return;
  it->second->corrupt.push_back(kind);
  it->second->changed.notify_all();
}

std::vector<OutMessage> FakeBackend::written(const std::string& id) const {
  std::lock_guard lock(mutex_);
  auto it = devices_.find(id);
  return it == devices_.end() ? std::vector<OutMessage>{} : it->second->written;
}

std::uint64_t FakeBackend::produced(const std::string& id) const {
  std::lock_guard lock(mutex_);
  auto it = devices_.find(id);
  return it == devices_.end() ? 0 : it->second->produced;
}

std::uint64_t FakeBackend::opens(const std::string& id) const {
  std::lock_guard lock(mutex_);
  auto it = devices_.find(id);
  return it == devices_.end() ? 0 : it->second->opens;
}

}  // namespace demtrack::drivers
