// Shared pieces of the station suites: a daemon configuration for the
// simulated standard station, a loopback UDP receiver, a frame-capturing
// sink and angle helpers.
#pragma once

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "daemon/config/daemon_config.hpp"
#include "daemon/outputs/frame_sink.hpp"
#include "daemon/station/station.hpp"
#include "fusion/calibration_procedure.hpp"

namespace demtrack::daemon::test {

/// The default simulated configuration (daemon/config/demtrackd.toml's
/// content) without outputs, at `rate_hz`, calibrated by the short
/// standard plan (8.8 s; the suites using it test streams, outputs and
/// recordings: default_accuracy_test.cpp scores the shipped full plan).
inline DaemonConfig simulated_config(double rate_hz = 100, std::uint64_t seed = 1) {
  DaemonConfig c;
  c.source = SourceKind::simulated;
  c.simulation.trainee.seed = seed;
  c.simulation.auto_calibrate = true;
  c.simulation.trainee.calibration = fusion::CalibrationPlan::standard();
  c.fusion.output_rate_hz = rate_hz;
  return c;
}

inline StationOptions virtual_options() {
  StationOptions o;
  o.virtual_clock = true;
  o.start_ns = 1'000'000'000;
  o.sink_queue_capacity = 1 << 15;  // the virtual clock outruns any sink: keep every frame
  return o;
}

/// Angle of the rotation between two unit quaternions, rad, in [0, π].
inline double angle_between(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  const double d = std::abs(a.normalized().dot(b.normalized()));
  return 2.0 * std::acos(std::min(1.0, d));
}

/// A sink keeping a copy of every frame it is given.
class CaptureSink final : public FrameSink {
 public:
  std::string name() const override { return "capture"; }
  void write(const fusion::Frame& f) override {
    std::lock_guard lock(mutex_);
    frames_.push_back(f);
  }
  SinkStats stats() const override {
    std::lock_guard lock(mutex_);
    SinkStats s;
    s.frames = frames_.size();
    return s;
  }
  std::vector<fusion::Frame> frames() const {
    std::lock_guard lock(mutex_);
    return frames_;
  }

 private:
  mutable std::mutex mutex_;
  std::vector<fusion::Frame> frames_;
};

/// Receives UDP datagrams on 127.0.0.1:<ephemeral port> on its own thread.
class UdpReceiver {
 public:
  UdpReceiver() {
    fd_ = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    int big = 16 << 20;
    setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &big, sizeof(big));
    timeval tv{0, 20'000};
    setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof(tv));
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    a.sin_port = 0;
    // A failed bind shows as port() 0, to which every send fails.
    if (bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof(a)) != 0) bind_failed_ = true;
    socklen_t len = sizeof(a);
    getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len);
    port_ = bind_failed_ ? 0 : ntohs(a.sin_port);
    thread_ = std::thread([this] {
      std::vector<std::uint8_t> buf(65536);
      while (!stop_.load()) {
        const ssize_t n = recv(fd_, buf.data(), buf.size(), 0);
        if (n <= 0) continue;
        std::lock_guard lock(mutex_);
        datagrams_.emplace_back(buf.begin(), buf.begin() + n);
      }
    });
  }
  ~UdpReceiver() {
    stop_.store(true);
    thread_.join();
    close(fd_);
  }
  std::uint16_t port() const { return port_; }
  /// Waits until no datagram arrived for `quiet_ms`, then returns them all.
  std::vector<std::vector<std::uint8_t>> drain(int quiet_ms = 200) {
    std::size_t last = static_cast<std::size_t>(-1);
    for (;;) {
      std::this_thread::sleep_for(std::chrono::milliseconds(quiet_ms));
      std::lock_guard lock(mutex_);
      if (datagrams_.size() == last) return datagrams_;
      last = datagrams_.size();
    }
  }

 private:
  int fd_ = -1;
  std::uint16_t port_ = 0;
  bool bind_failed_ = false;
  std::atomic<bool> stop_{false};
  std::mutex mutex_;
  std::vector<std::vector<std::uint8_t>> datagrams_;
  std::thread thread_;
};

}  // namespace demtrack::daemon::test
