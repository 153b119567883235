// The native DEM stream: every joint's DEM pose, twist, DEM rates, world
// pose and flags, bit-exact f64, for simulators that link client/
// (client/demtrack_client.hpp defines the format). Over UDP (loopback by
// default) a frame is split into parts < 1400 bytes; over a Unix datagram
// socket it is one datagram. Frames are decimated to rate_hz (0: all).
#pragma once

#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "client/demtrack_client.hpp"
#include "daemon/outputs/datagram_frame_sender.hpp"
#include "daemon/outputs/datagram_socket.hpp"
#include "daemon/outputs/frame_sink.hpp"
#include "daemon/outputs/output_options.hpp"
#include "daemon/outputs/output_rate.hpp"
#include "fusion/frame.hpp"

namespace demtrack::daemon {

/// Our frame in the stream's vocabulary (stream_seq set by the caller).
void to_stream_frame(const fusion::Frame& frame, client::Frame& out);

/// The record flags of one joint (client::JointFlag bits | source << 8).
std::uint16_t stream_flags(const fusion::JointFlags& flags);

class DemStreamSink final : public FrameSink {
 public:
  /// max_datagram: kMaxUdpDatagram for UDP, 0 (one part) for Unix.
  DemStreamSink(std::string name, std::unique_ptr<DatagramSocket> socket, std::size_t max_datagram,
                double rate_hz);
  std::string name() const override { return name_; }
  void write(const fusion::Frame& frame) override;
  /// Non-blocking datagram sends (daemon/outputs/datagram_socket.hpp).
  bool never_waits() const override { return true; }
  SinkStats stats() const override;

 private:
  std::string name_;
  DatagramFrameSender sender_;
  std::size_t max_datagram_;
  OutputRate rate_;
  std::uint64_t stream_seq_ = 0;
  client::Frame scratch_;
  std::vector<std::uint8_t> bytes_;
  std::vector<std::size_t> ends_;
};

/// The daemon's factory: UDP to address:port, or the Unix datagram socket
/// unix_path when set. Null and `error` on a bad address or socket error.
std::unique_ptr<FrameSink> make_dem_stream_sink(const DemStreamOptions& options,
                                                const skel::Skeleton& skeleton, std::string& error);

}  // namespace demtrack::daemon
