// Shared pieces of the live-source suites: fake devices whose payloads
// come from the real encoders (5DT reports, Xbus MTData2 frames), an
// event/packet recorder standing in for the station's inbox, a log
// capture, and polling with a generous deadline (the tests assert on
// order and content, never on timing).
#pragma once

#include <gtest/gtest.h>
#include <spdlog/sinks/ringbuffer_sink.h>
#include <spdlog/spdlog.h>

#include <Eigen/Geometry>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "daemon/config/config_loader.hpp"
#include "daemon/config/config_profiles.hpp"
#include "daemon/station/device_backends.hpp"
#include "daemon/station/station_source.hpp"
#include "devices/glove_5dt/glove_5dt.hpp"
#include "devices/xbus/xbus_config.hpp"
#include "devices/xbus/xbus_frame.hpp"
#include "devices/xbus/xbus_mtdata2.hpp"
#include "drivers/fake_transport.hpp"

namespace demtrack::daemon::test {

/// A built-in profile by name (devices/profiles); throws when missing.
inline DeviceProfile builtin_profile(const std::string& name) {
  const ProfileCatalog catalog = load_profile_catalog(profile_search_dirs({}));
  const DeviceProfile* p = catalog.find(name);
  if (p == nullptr) throw std::runtime_error("no built-in profile " + name);
  return *p;
}

/// A wired right-hand 5DT Data Glove Ultra 14 (PID 0x0000) on hidraw,
/// streaming every `period`; sensor values follow n so reports differ.
inline drivers::FakeDeviceSpec glove_spec(
    const std::string& serial, std::chrono::nanoseconds period = std::chrono::milliseconds(5)) {
  drivers::FakeDeviceSpec s;
  s.info.transport = Transport::hid;
  s.info.vendor_id = 0x5D70;
  s.info.product_id = 0x0000;
  s.info.serial = serial;
  s.info.path = "/dev/hidraw-" + serial;
  s.info.manufacturer = "5DT";
  s.info.product = "Data Glove Ultra 14";
  s.period = period;
  const Glove5dtModel model = *glove_5dt_model(0x0000);
  s.payload = [model](std::uint64_t n) {
    GloveSample g;
    for (std::size_t i = 0; i < kGloveSensorCount; ++i) {
      const double raw = static_cast<double>((n * 7 + i * 131) % 4096);
      g.set(static_cast<GloveSensor>(i), raw, raw / 4096.0);
    }
    const auto r = encode_5dt_report(model, g);
    return std::vector<std::uint8_t>(r.begin(), r.end());
  };
  return s;
}

/// The output configuration of the xsens-mti-usb profile (what the start
/// sequence sets).
inline xbus::OutputConfiguration mti_profile_configuration() {
  return builtin_profile("xsens-mti-usb").xbus->output;
}

/// What a unit configured with MT Manager might stream instead:
/// orientation and rate of turn at 400 Hz only.
inline xbus::OutputConfiguration mt_manager_configuration() {
  xbus::OutputConfiguration c;
  for (const auto type : {xbus::DataType::quaternion, xbus::DataType::rate_of_turn}) {
    xbus::OutputItem item;
    item.type = type;
    item.rate_hz = 400;
    c.items.push_back(item);
  }
  return c;
}

/// The device side of a fake Xsens MTi: an xbus::DeviceResponder answers
/// the host's usb_out writes (each reply read back as one IN transfer) and
/// MTData2 flows only while it measures, in its current configuration. Has
/// its own lock, so tests may look and steer while the device runs.
struct FakeMti {
  /// An MTi powers up measuring with its stored configuration.
  explicit FakeMti(xbus::OutputConfiguration stored, bool measuring = true)
      : responder(std::move(stored), measuring) {}

  mutable std::mutex mutex;
  xbus::DeviceResponder responder;
  bool silent = false;  ///< true: writes are never answered
  /// Called before each host message is answered (fault injection, e.g.
  /// re-arming responder.fail_next).
  std::function<void(const xbus::Message&, xbus::DeviceResponder&)> before_answer;
  std::vector<std::uint8_t> host_mids;     ///< every message the host sent, in order
  std::uint64_t mtdata2_unconfigured = 0;  ///< MTData2 sent before any SetOutputConfiguration
  bool configured = false;                 ///< a SetOutputConfiguration was accepted
  /// Packet n of the first MTData2 after the last GoToMeasurementAck.
  std::optional<std::uint64_t> first_measured_n;
  bool ack_pending = false;

  std::vector<std::uint8_t> mids() const {
    std::lock_guard lock(mutex);
    return host_mids;
  }
  std::uint64_t unconfigured_mtdata2() const {
    std::lock_guard lock(mutex);
    return mtdata2_unconfigured;
  }
};

/// The sample an MTi sends as packet n: a slow rotation about z.
inline ImuSample mti_sample(std::uint64_t n) {
  ImuSample imu;
  imu.counter = static_cast<std::uint32_t>(n);
  imu.device_ns = static_cast<std::int64_t>(n) * 10'000'000;
  const double angle = 0.001 * static_cast<double>(n);
  imu.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()));
  imu.gyro = Eigen::Vector3d(0, 0, 0.1);
  imu.delta_q = Eigen::Quaterniond(Eigen::AngleAxisd(0.001, Eigen::Vector3d::UnitZ()));
  imu.accel = Eigen::Vector3d(0, 0, 9.81);
  imu.mag = Eigen::Vector3d(0.4, 0, -0.2);
  return imu;
}

/// An Xsens MTi on direct USB, answering the Xbus start sequence through
/// `mti` (default: powered up measuring in the xsens-mti-usb profile's own
/// output configuration) and streaming MTData2 every `period` while it
/// measures.
inline drivers::FakeDeviceSpec xsens_spec(
    const std::string& serial, std::chrono::nanoseconds period = std::chrono::milliseconds(5),
    std::shared_ptr<FakeMti> mti = nullptr) {
  if (!mti) mti = std::make_shared<FakeMti>(mti_profile_configuration());
  drivers::FakeDeviceSpec s;
  s.info.transport = Transport::usb;
  s.info.vendor_id = 0x2639;
  s.info.product_id = 0x0003;
  s.info.serial = serial;
  s.info.path = "001:0" + serial.substr(serial.size() - 2);
  s.info.manufacturer = "Xsens";
  s.info.product = "MTi-300";
  s.period = period;
  s.streaming = [mti] {
    std::lock_guard lock(mti->mutex);
    return mti->responder.measuring();
  };
  s.on_write = [mti](const drivers::OutMessage& w) {
    std::vector<std::vector<std::uint8_t>> out;
    if (w.request != drivers::Request::usb_out) return out;
    std::lock_guard lock(mti->mutex);
    DecodeErrors errors;
    xbus::StreamReassembler host(errors);
    host.feed(w.data);
    xbus::Message m;
    while (host.next(m)) {
      mti->host_mids.push_back(m.mid);
      if (mti->silent) continue;
      if (mti->before_answer) mti->before_answer(m, mti->responder);
      std::vector<xbus::Message> replies;
      mti->responder.on_host_message(m, replies);
      for (const auto& r : replies) {
        if (r.mid == xbus::mid::kOutputConfiguration && !m.data.empty()) mti->configured = true;
        if (r.mid == xbus::mid::kGoToMeasurementAck) {
          mti->ack_pending = true;
          mti->first_measured_n.reset();
        }
        out.push_back(xbus::encode(r));
      }
    }
    return out;
  };
  s.payload = [mti](std::uint64_t n) {
    std::lock_guard lock(mti->mutex);
    std::string why;
    // Config mode is excluded by `streaming` (same lock as on_write), unless
    // a test switched it in between: then an empty transfer.
    if (!mti->responder.measuring()) return std::vector<std::uint8_t>{};
    const auto m = mti->responder.measurement(mti_sample(n), why);
    if (!m) throw std::runtime_error("fake MTi: " + why);
    if (!mti->configured) ++mti->mtdata2_unconfigured;
    if (mti->ack_pending) {
      mti->ack_pending = false;
      mti->first_measured_n = n;
    }
    return xbus::encode(*m);
  };
  return s;
}

/// A backend whose devices refuse to open for lack of permission while
/// `locked` (as a hidraw node without the udev rule does).
class LockedBackend final : public drivers::DeviceBackend {
 public:
  explicit LockedBackend(std::shared_ptr<drivers::FakeBackend> inner) : inner_(std::move(inner)) {}
  Transport transport() const override { return inner_->transport(); }
  std::vector<drivers::DeviceInfo> enumerate() override { return inner_->enumerate(); }
  OpenResult open(const drivers::DeviceInfo& d) override {
    ++attempts;
    if (locked.load()) {
      OpenResult r;
      r.error = drivers::error_from_errno(EACCES, "open " + d.path);
      return r;
    }
    return inner_->open(d);
  }
  std::uint64_t subscribe_hotplug(HotplugCallback cb) override {
    return inner_->subscribe_hotplug(std::move(cb));
  }
  void unsubscribe_hotplug(std::uint64_t t) override { inner_->unsubscribe_hotplug(t); }
  std::atomic<bool> locked{true};
  std::atomic<int> attempts{0};

 private:
  std::shared_ptr<drivers::FakeBackend> inner_;
};

/// A configuration from TOML text (a failure is a test failure).
inline DaemonConfig config_from(const std::string& text) {
  auto r = parse_config(text, "live-test.toml");
  if (!r.config) {
    ADD_FAILURE() << (r.errors.empty() ? "no config" : r.errors[0].to_string());
    return {};
  }
  return *r.config;
}

/// One fake backend per transport, handed out by the factory.
struct Fakes {
  std::shared_ptr<drivers::FakeBackend> hid =
      std::make_shared<drivers::FakeBackend>(Transport::hid);
  std::shared_ptr<drivers::FakeBackend> usb =
      std::make_shared<drivers::FakeBackend>(Transport::usb);
  BackendFactory factory() {
    return [this](Transport t) -> std::shared_ptr<drivers::DeviceBackend> {
      if (t == Transport::hid) return hid;
      if (t == Transport::usb) return usb;
      return nullptr;
    };
  }
};

/// Polls `done` every 2 ms until it holds or `limit` passes.
inline bool wait_for(const std::function<bool()>& done,
                     std::chrono::milliseconds limit = std::chrono::seconds(10)) {
  const auto deadline = std::chrono::steady_clock::now() + limit;
  while (std::chrono::steady_clock::now() < deadline) {
    if (done()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return done();
}

/// The station's inbox in miniature: keeps every event and packet.
class Recorder final : public SourceOutput {
 public:
  void packet(Packet&& p) override {
    std::lock_guard lock(mutex_);
    packets_.push_back(std::move(p));
  }
  void event(SourceEvent&& e) override {
    std::lock_guard lock(mutex_);
    events_.push_back(std::move(e));
  }
  std::vector<SourceEvent> events() const {
    std::lock_guard lock(mutex_);
    return events_;
  }
  std::vector<SourceEvent> events_of(const std::string& slot) const {
    std::vector<SourceEvent> out;
    for (auto& e : events())
      if (e.slot == slot) out.push_back(e);
    return out;
  }
  std::size_t count(const std::string& slot, SourceEvent::Action a) const {
    std::size_t n = 0;
    for (const auto& e : events())
      if (e.slot == slot && e.action == a) ++n;
    return n;
  }
  std::size_t packets_from(const std::string& device_id) const {
    std::lock_guard lock(mutex_);
    std::size_t n = 0;
    for (const auto& p : packets_)
      if (p.device_id == device_id) ++n;
    return n;
  }
  std::vector<Packet> packets() const {
    std::lock_guard lock(mutex_);
    return packets_;
  }

 private:
  mutable std::mutex mutex_;
  std::vector<SourceEvent> events_;
  std::vector<Packet> packets_;
};

/// Captures the default logger's messages while alive.
class LogCapture {
 public:
  LogCapture() : sink_(std::make_shared<spdlog::sinks::ringbuffer_sink_mt>(4096)) {
    spdlog::default_logger()->sinks().push_back(sink_);
  }
  ~LogCapture() {
    auto& sinks = spdlog::default_logger()->sinks();
    std::erase(sinks, std::static_pointer_cast<spdlog::sinks::sink>(sink_));
  }
  LogCapture(const LogCapture&) = delete;
  LogCapture& operator=(const LogCapture&) = delete;
  /// Messages at `level` containing `needle`.
  std::size_t count(spdlog::level::level_enum level, const std::string& needle) const {
    std::size_t n = 0;
    for (const auto& m : sink_->last_raw()) {
      if (m.level == level &&
          std::string_view(m.payload.data(), m.payload.size()).find(needle) != std::string::npos)
        ++n;
    }
    return n;
  }

 private:
  std::shared_ptr<spdlog::sinks::ringbuffer_sink_mt> sink_;
};

}  // namespace demtrack::daemon::test
