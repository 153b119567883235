// The datagram outputs' common half: send one frame's datagrams over a
// DatagramSocket and keep the output's counters (frames, datagrams, bytes,
// failed sends with the last reason) for the status, readable from any
// thread while the output's own thread sends.
#pragma once

#include <cstddef>
#include <memory>
#include <mutex>
#include <span>
#include <string>
#include <vector>

#include "daemon/outputs/datagram_socket.hpp"
#include "daemon/outputs/frame_sink.hpp"

namespace demtrack::daemon {

class DatagramFrameSender {
 public:
  explicit DatagramFrameSender(std::unique_ptr<DatagramSocket> socket)
      : socket_(std::move(socket)) {}

  /// Sends `count` datagrams, `datagram(i)` giving the i-th as a byte
  /// span, in one batch (DatagramSocket::send_batch), and counts them as
  /// one frame. A failed send is counted and the rest are still sent (one
  /// lost part does not lose the frame's others).
  template <typename DatagramAt>
  void send_frame(std::size_t count, DatagramAt&& datagram) {
    parts_.clear();
    for (std::size_t i = 0; i < count; ++i) parts_.push_back(datagram(i));
    const DatagramSocket::BatchResult r = socket_->send_batch(parts_, error_scratch_);
    std::lock_guard lock(mutex_);
    ++stats_.frames;
    stats_.messages += r.sent;
    stats_.bytes += r.bytes;
    stats_.errors += r.failed;
    if (r.failed > 0) stats_.last_error = error_scratch_;
    stats_.refused += r.refused;
    if (r.refused > 0) last_refused_frame_ = stats_.frames;
  }

  SinkStats stats() const {
    std::lock_guard lock(mutex_);
    SinkStats s = stats_;
    s.not_listening = s.refused > 0 && s.frames - last_refused_frame_ < kReceiverWindowFrames;
    return s;
  }

 private:
  std::unique_ptr<DatagramSocket> socket_;
  std::string error_scratch_;  // only the sending thread touches these two
  std::vector<std::span<const std::uint8_t>> parts_;
  mutable std::mutex mutex_;
  SinkStats stats_;
  std::uint64_t last_refused_frame_ = 0;
};

}  // namespace demtrack::daemon
