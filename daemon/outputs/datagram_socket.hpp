// A connected, non-blocking datagram socket for the outputs: UDP to a
// host:port or a Unix datagram socket path. Sends never block; a full
// buffer or an absent receiver is a failed send the caller counts.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>

namespace demtrack::daemon {

class DatagramSocket {
 public:
  /// UDP to `address` (numeric IPv4/IPv6, or "localhost") and `port`.
  /// Null and `error` on a bad address or a socket error.
  static std::unique_ptr<DatagramSocket> udp(const std::string& address, std::uint16_t port,
                                             std::string& error);
  /// A Unix datagram socket sending to `path` (the receiver binds it; it
  /// need not exist yet: sends fail and are counted until it does).
  static std::unique_ptr<DatagramSocket> unix_path(const std::string& path, std::string& error);

  ~DatagramSocket();
  DatagramSocket(const DatagramSocket&) = delete;
  DatagramSocket& operator=(const DatagramSocket&) = delete;

  struct BatchResult {
    std::size_t sent = 0;    ///< datagrams sent whole
    std::size_t bytes = 0;   ///< their bytes
    std::size_t failed = 0;  ///< datagrams not sent (or cut short), for another reason than:
    /// Datagrams refused because nothing listens at the destination
    /// (ECONNREFUSED from the ICMP port-unreachable of an earlier one; a
    /// Unix socket path without a receiver): a normal state while the
    /// receiver is not started, not an error.
    std::size_t refused = 0;
  };
  /// Sends every datagram of `datagrams` in order without blocking, with
  /// as few system calls as the kernel allows (sendmmsg: one for a whole
  /// frame's parts, where send() takes one each). A datagram that fails is
  /// counted and skipped, the rest are still sent; `error` gets the last
  /// failure's text.
  BatchResult send_batch(std::span<const std::span<const std::uint8_t>> datagrams,
                         std::string& error);

 private:
  DatagramSocket() = default;
  int fd_ = -1;
  std::string peer_;  // for messages
  bool connected_ = false;
  std::string unix_path_;
  // send_batch's scratch, reused frame to frame.
  struct Batch;
  std::unique_ptr<Batch> batch_;
};

}  // namespace demtrack::daemon
