#include "daemon/outputs/datagram_socket.hpp"

#include <fcntl.h>
#include <netdb.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <system_error>
#include <vector>

namespace demtrack::daemon {

std::unique_ptr<DatagramSocket> DatagramSocket::udp(const std::string& address, std::uint16_t port,
                                                    std::string& error) {
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_DGRAM;
  // Numeric addresses only (plus "localhost"): a sink must not stall the
  // daemon's start on a DNS lookup.
  hints.ai_flags = AI_NUMERICSERV | (address == "localhost" ? 0 : AI_NUMERICHOST);
  addrinfo* found = nullptr;
  const std::string service = std::to_string(port);
  if (const int rc = ::getaddrinfo(address.c_str(), service.c_str(), &hints, &found); rc != 0) {
    error = "bad address '" + address + "': " + ::gai_strerror(rc);
    return nullptr;
  }
  std::unique_ptr<DatagramSocket> s(new DatagramSocket);
  s->peer_ = address + ":" + service;
  for (addrinfo* a = found; a != nullptr; a = a->ai_next) {
    const int fd = ::socket(a->ai_family, a->ai_socktype | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (fd < 0) {
      error = std::string("socket: ") + std::generic_category().message(errno);
      continue;
    }
    // connect() on UDP only fixes the peer: sends go there, and ICMP
    // "port unreachable" comes back as a counted ECONNREFUSED.
    if (::connect(fd, a->ai_addr, a->ai_addrlen) != 0) {
      error = "connect " + s->peer_ + ": " + std::generic_category().message(errno);
      ::close(fd);
      continue;
    }
    s->fd_ = fd;
    s->connected_ = true;
    break;
  }
  ::freeaddrinfo(found);
  if (s->fd_ < 0) return nullptr;
  error.clear();
  return s;
}

std::unique_ptr<DatagramSocket> DatagramSocket::unix_path(const std::string& path,
                                                          std::string& error) {
  sockaddr_un addr{};
  if (path.empty() || path.size() >= sizeof(addr.sun_path)) {
    error = "bad Unix socket path '" + path + "' (empty or longer than " +
            std::to_string(sizeof(addr.sun_path) - 1) + " bytes)";
    return nullptr;
  }
  const int fd = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd < 0) {
    error = std::string("socket: ") + std::generic_category().message(errno);
    return nullptr;
  }
  std::unique_ptr<DatagramSocket> s(new DatagramSocket);
  s->fd_ = fd;
  s->peer_ = path;
  s->unix_path_ = path;
  return s;
}

struct DatagramSocket::Batch {
  std::vector<mmsghdr> headers;
  std::vector<iovec> parts;
  sockaddr_un unix_addr{};
};

DatagramSocket::~DatagramSocket() {
  if (fd_ >= 0) ::close(fd_);
}

DatagramSocket::BatchResult DatagramSocket::send_batch(
    std::span<const std::span<const std::uint8_t>> datagrams, std::string& error) {
  if (!batch_) batch_ = std::make_unique<Batch>();
  Batch& b = *batch_;
  const std::size_t n = datagrams.size();
  b.headers.assign(n, mmsghdr{});
  b.parts.resize(n);
  if (!connected_) {
    // Unix: addressed every time, so a receiver that binds later (or
    // restarts) is picked up without reconnecting.
    b.unix_addr = {};
    b.unix_addr.sun_family = AF_UNIX;
    std::memcpy(b.unix_addr.sun_path, unix_path_.data(), unix_path_.size());
  }
  for (std::size_t i = 0; i < n; ++i) {
    // iovec's base is not const; sendmmsg only reads it.
    b.parts[i].iov_base = const_cast<std::uint8_t*>(datagrams[i].data());
    b.parts[i].iov_len = datagrams[i].size();
    msghdr& h = b.headers[i].msg_hdr;
    h.msg_iov = &b.parts[i];
    h.msg_iovlen = 1;
    if (!connected_) {
      h.msg_name = &b.unix_addr;
      h.msg_namelen = sizeof(b.unix_addr);
    }
  }
  BatchResult r;
  std::size_t i = 0;
  while (i < n) {
    const int done =
        ::sendmmsg(fd_, &b.headers[i], static_cast<unsigned>(n - i), MSG_DONTWAIT | MSG_NOSIGNAL);
    if (done < 0) {
      // Datagram i failed: count it, go on with the next.
      const int e = errno;
      if (e == ECONNREFUSED || (!connected_ && e == ENOENT)) {
        ++r.refused;
      } else {
        error = "send to " + peer_ + ": " + std::generic_category().message(e);
        ++r.failed;
      }
      ++i;
      continue;
    }
    for (int k = 0; k < done; ++k, ++i) {
      if (b.headers[i].msg_len == datagrams[i].size()) {
        ++r.sent;
        r.bytes += datagrams[i].size();
      } else {
        error = "send to " + peer_ + ": short datagram (" + std::to_string(b.headers[i].msg_len) +
                " of " + std::to_string(datagrams[i].size()) + " bytes)";
        ++r.failed;
      }
    }
  }
  return r;
}

}  // namespace demtrack::daemon
